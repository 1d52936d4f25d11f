#include "agent/train/checkpoint.h"

#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>

#include "sim/csv.h"
#include "util/file.h"

namespace armtwin::agent {
namespace {

constexpr char kMagic[12] = {'A', 'R', 'M', 'T', 'W', 'I', 'N', '\0', 'C', 'K', 'P', 'T'};

std::uint64_t Fnv1a64(const std::string& data) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : data) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

// Appends plain values to a byte string (host order: x86-64 little endian).
class Writer {
 public:
  template <typename T>
  void Put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void PutString(const std::string& s) {
    Put<std::uint64_t>(s.size());
    out_.append(s);
  }
  void PutFloats(const float* data, std::uint64_t n) {
    Put<std::uint64_t>(n);
    if (n > 0) out_.append(reinterpret_cast<const char*>(data), n * sizeof(float));
  }
  void PutVector(const Vector& v) { PutFloats(v.data(), static_cast<std::uint64_t>(v.size())); }
  // The first `cols` columns of `m`.
  void PutColumns(const Matrix& m, Eigen::Index cols) {
    Put<std::int64_t>(m.rows());
    Put<std::int64_t>(cols);
    PutFloats(m.data(), static_cast<std::uint64_t>(m.rows() * cols));
  }
  const std::string& bytes() const { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& data, std::string path) : data_(data), path_(std::move(path)) {}
  template <typename T>
  T Get() {
    T v;
    Need(sizeof(T));
    std::memcpy(&v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string GetString() {
    const auto n = Get<std::uint64_t>();
    Need(n);
    std::string s = data_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  Vector GetVector() {
    const auto n = Get<std::uint64_t>();
    Need(n * sizeof(float));
    Vector v(static_cast<Eigen::Index>(n));
    // memcpy with a null pointer is undefined even for 0 bytes (an empty
    // Eigen vector's data() is null).
    if (n > 0) std::memcpy(v.data(), data_.data() + pos_, n * sizeof(float));
    pos_ += n * sizeof(float);
    return v;
  }
  // Fills the first columns of `m` (already sized rows × capacity).
  void GetColumns(Matrix* m, const char* what) {
    const auto rows = Get<std::int64_t>();
    const auto cols = Get<std::int64_t>();
    if (rows != m->rows() || cols < 0 || cols > m->cols()) Fail(std::string("replay buffer ") + what + " shape differs");
    const Vector flat = GetVector();
    if (flat.size() != rows * cols) Fail(std::string("replay buffer ") + what + " size differs");
    if (flat.size() > 0) {
      std::memcpy(m->data(), flat.data(), static_cast<std::size_t>(flat.size()) * sizeof(float));
    }
  }
  [[noreturn]] void Fail(const std::string& why) const {
    throw CheckpointError("checkpoint '" + path_ + "': " + why);
  }
  bool at_end() const { return pos_ == data_.size(); }

 private:
  void Need(std::uint64_t n) const {
    if (pos_ + n > data_.size()) Fail("truncated");
  }
  const std::string& data_;
  std::string path_;
  std::size_t pos_ = 0;
};

void PutNet(Writer& w, const Mlp& net) {
  w.Put<std::uint64_t>(net.sizes().size());
  for (int s : net.sizes()) w.Put<std::int64_t>(s);
  w.PutVector(net.params());
}

void GetNet(Reader& r, Mlp& net, const char* what) {
  const auto n = r.Get<std::uint64_t>();
  std::vector<int> sizes;
  for (std::uint64_t i = 0; i < n && i < 64; ++i) sizes.push_back(static_cast<int>(r.Get<std::int64_t>()));
  if (sizes != net.sizes()) r.Fail(std::string(what) + ": network shape differs from the config's");
  Vector params = r.GetVector();
  if (params.size() != net.num_params()) r.Fail(std::string(what) + ": parameter count differs");
  net.params() = params;
}

void PutAdam(Writer& w, const Adam& adam) {
  w.Put<std::int64_t>(adam.t());
  w.PutVector(adam.m());
  w.PutVector(adam.v());
}

void GetAdam(Reader& r, Adam& adam, const char* what) {
  const auto t = r.Get<std::int64_t>();
  const Vector m = r.GetVector();
  const Vector v = r.GetVector();
  try {
    adam.SetState(m, v, t);
  } catch (const std::exception& e) {
    r.Fail(std::string(what) + ": " + e.what());
  }
}

void PutPair(Writer& w, DdpgAgent& pair, CheckpointKind kind) {
  w.Put<std::int64_t>(pair.updates());
  PutNet(w, pair.actor());
  PutNet(w, pair.actor_target());
  for (int i = 0; i < 2; ++i) {
    PutNet(w, pair.critic(i));
    PutNet(w, pair.critic_target(i));
  }
  PutAdam(w, pair.actor_optimizer());
  PutAdam(w, pair.critic_optimizer(0));
  PutAdam(w, pair.critic_optimizer(1));
  w.PutVector(pair.ou_noise().state());
  const ReplayBuffer::Storage& st = pair.buffer().storage();
  const Eigen::Index size = kind == CheckpointKind::kFull ? st.size : 0;
  w.Put<std::int64_t>(kind == CheckpointKind::kFull ? st.head : 0);
  w.Put<std::int64_t>(size);
  w.PutColumns(st.states, size);
  w.PutColumns(st.actions, size);
  w.PutFloats(st.rewards.data(), static_cast<std::uint64_t>(size));
  w.PutFloats(st.terminals.data(), static_cast<std::uint64_t>(size));
  w.PutColumns(st.next_states, size);
  w.PutFloats(st.discounts.data(), static_cast<std::uint64_t>(size));
}

// With `restore_buffer` false the buffer's part is read and checked but the
// pair's buffer is left as it is.
void GetPair(Reader& r, DdpgAgent& pair, const char* name, bool restore_buffer = true) {
  pair.set_updates(r.Get<std::int64_t>());
  GetNet(r, pair.actor(), name);
  GetNet(r, pair.actor_target(), name);
  for (int i = 0; i < 2; ++i) {
    GetNet(r, pair.critic(i), name);
    GetNet(r, pair.critic_target(i), name);
  }
  GetAdam(r, pair.actor_optimizer(), name);
  GetAdam(r, pair.critic_optimizer(0), name);
  GetAdam(r, pair.critic_optimizer(1), name);
  const Vector ou = r.GetVector();
  if (ou.size() != pair.ou_noise().state().size()) r.Fail(std::string(name) + ": noise size differs");
  pair.ou_noise().set_state(ou);
  ReplayBuffer& buffer = pair.buffer();
  ReplayBuffer::Storage st;
  st.states = Matrix::Zero(buffer.state_size(), buffer.capacity());
  st.actions = Matrix::Zero(buffer.action_size(), buffer.capacity());
  st.rewards = Vector::Zero(buffer.capacity());
  st.terminals = Vector::Zero(buffer.capacity());
  st.next_states = Matrix::Zero(buffer.state_size(), buffer.capacity());
  st.discounts = Vector::Zero(buffer.capacity());
  st.head = r.Get<std::int64_t>();
  st.size = r.Get<std::int64_t>();
  r.GetColumns(&st.states, "states");
  r.GetColumns(&st.actions, "actions");
  auto get_entries = [&](Vector* v, const char* what) {
    const Vector part = r.GetVector();
    if (part.size() != st.size) r.Fail(std::string("replay buffer ") + what + " size differs");
    v->head(part.size()) = part;
  };
  get_entries(&st.rewards, "rewards");
  get_entries(&st.terminals, "terminals");
  r.GetColumns(&st.next_states, "next states");
  get_entries(&st.discounts, "discounts");
  if (!restore_buffer) return;
  try {
    buffer.Restore(std::move(st));
  } catch (const std::exception& e) {
    r.Fail(std::string(name) + " replay buffer: " + e.what());
  }
}

// Reads a file and checks its header and checksum; returns the payload.
std::string ReadPayload(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError("checkpoint '" + path + "': cannot open");
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t header = sizeof(kMagic) + sizeof(std::uint32_t) + 2 * sizeof(std::uint64_t);
  if (all.empty()) throw CheckpointError("checkpoint '" + path + "': empty file");
  if (all.size() < sizeof(kMagic) || std::memcmp(all.data(), kMagic, sizeof(kMagic)) != 0) {
    throw CheckpointError("checkpoint '" + path + "': not an armtwin checkpoint");
  }
  if (all.size() < header) {
    throw CheckpointError("checkpoint '" + path + "': truncated: " + std::to_string(all.size()) +
                          " bytes, shorter than its " + std::to_string(header) + "-byte header");
  }
  std::uint32_t version = 0;
  std::uint64_t length = 0, checksum = 0;
  std::memcpy(&version, all.data() + sizeof(kMagic), sizeof(version));
  std::memcpy(&length, all.data() + sizeof(kMagic) + 4, sizeof(length));
  std::memcpy(&checksum, all.data() + sizeof(kMagic) + 12, sizeof(checksum));
  if (version != kCheckpointVersion) {
    throw CheckpointError("checkpoint '" + path + "': format version " + std::to_string(version) +
                          ", this build reads version " + std::to_string(kCheckpointVersion));
  }
  // A torn write shows as a short file; a flipped byte anywhere, the length
  // field's included, as a length or checksum mismatch.
  const std::uint64_t have = all.size() - header;
  if (have != length) {
    throw CheckpointError("checkpoint '" + path + "': " + (have < length ? "truncated" : "longer than its header says") +
                          ": the header gives a payload of " + std::to_string(length) + " bytes, the file holds " +
                          std::to_string(have));
  }
  std::string payload = all.substr(header);
  if (Fnv1a64(payload) != checksum) {
    throw CheckpointError("checkpoint '" + path + "': checksum mismatch (corrupt): the header's FNV-1a-64 is " +
                          std::to_string(checksum) + ", the payload's " + std::to_string(Fnv1a64(payload)));
  }
  return payload;
}

// The payload of a checkpoint of `trainer`.
std::string EncodePayload(Trainer& trainer, const std::string& config_text, CheckpointKind kind) {
  Writer w;
  w.Put<std::uint32_t>(kind == CheckpointKind::kFull ? 0u : 1u);
  w.PutString(config_text);
  w.Put<std::int64_t>(trainer.stage());
  w.Put<std::int64_t>(trainer.episodes());
  w.Put<std::int64_t>(trainer.stage_episodes());
  w.Put<std::int64_t>(trainer.total_steps());
  w.Put<std::uint64_t>(trainer.stage_endings().size());
  for (StageEnding e : trainer.stage_endings()) w.PutString(util::NameOf(e));
  std::ostringstream rng;
  trainer.rng().Save(rng);
  w.PutString(rng.str());
  PutPair(w, trainer.pair1(), kind);
  PutPair(w, trainer.pair2(), kind);
  return w.bytes();
}

// Restores a payload into `trainer`; `where` names it in errors.
void DecodePayload(const std::string& payload, const std::string& where, Trainer& trainer, bool restore_buffers);

}  // namespace

void SaveCheckpoint(const std::string& path, Trainer& trainer, const std::string& config_text,
                    CheckpointKind kind) {
  const std::string payload = EncodePayload(trainer, config_text, kind);
  util::AtomicFile file(path);
  std::ofstream& out = file.stream();
  out.write(kMagic, sizeof(kMagic));
  const std::uint32_t version = kCheckpointVersion;
  const std::uint64_t length = payload.size(), checksum = Fnv1a64(payload);
  out.write(reinterpret_cast<const char*>(&version), sizeof(version));
  out.write(reinterpret_cast<const char*>(&length), sizeof(length));
  out.write(reinterpret_cast<const char*>(&checksum), sizeof(checksum));
  out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
  file.Commit();
}

std::string ReadCheckpointConfig(const std::string& path) {
  const std::string payload = ReadPayload(path);
  Reader r(payload, path);
  r.Get<std::uint32_t>();
  return r.GetString();
}

void LoadCheckpoint(const std::string& path, Trainer& trainer) {
  DecodePayload(ReadPayload(path), path, trainer, true);
}

std::string SaveTrainerState(Trainer& trainer) { return EncodePayload(trainer, "", CheckpointKind::kPolicy); }

void RestoreTrainerState(const std::string& state, Trainer& trainer) {
  DecodePayload(state, "the trainer's saved state", trainer, false);
}

namespace {

void DecodePayload(const std::string& payload, const std::string& where, Trainer& trainer, bool restore_buffers) {
  Reader r(payload, where);
  r.Get<std::uint32_t>();  // kind: a policy file simply holds empty buffers
  r.GetString();           // config, read by ReadCheckpointConfig
  const auto stage = r.Get<std::int64_t>();
  const auto episodes = r.Get<std::int64_t>();
  const auto stage_episodes = r.Get<std::int64_t>();
  const auto total_steps = r.Get<std::int64_t>();
  const auto endings = r.Get<std::uint64_t>();
  std::vector<StageEnding> stage_endings;
  for (std::uint64_t i = 0; i < endings && i < 16; ++i) {
    const std::string name = r.GetString();
    const std::optional<StageEnding> why = util::ValueOf<StageEnding>(name);
    if (!why) r.Fail("unknown stage ending '" + name + "'");
    stage_endings.push_back(*why);
  }
  std::istringstream rng(r.GetString());
  trainer.rng().Load(rng);
  if (!rng) r.Fail("generator state unreadable");
  GetPair(r, trainer.pair1(), "pair1", restore_buffers);
  GetPair(r, trainer.pair2(), "pair2", restore_buffers);
  if (!r.at_end()) r.Fail("trailing bytes");
  trainer.RestoreProgress(static_cast<int>(stage), static_cast<int>(episodes), static_cast<int>(stage_episodes),
                          total_steps, stage_endings);
}

}  // namespace

}  // namespace armtwin::agent
