#include "agent/train/checkpoint.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "sim/csv.h"
#include "util/file.h"

namespace armtwin::agent {
namespace {

constexpr std::uintmax_t kMaxCheckpointBytes = std::uintmax_t{8} << 30;  // 8 GiB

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
    // Checked before anything is allocated or multiplied (n * 4 could wrap).
    if (n > (data_.size() - pos_) / sizeof(float)) {
      Fail("truncated: a vector of " + std::to_string(n) + " floats where " +
           std::to_string(data_.size() - pos_) + " bytes are left");
    }
    Vector v(static_cast<Eigen::Index>(n));
    // memcpy with a null pointer is undefined even for 0 bytes (an empty
    // Eigen vector's data() is null).
    if (n > 0) std::memcpy(v.data(), data_.data() + pos_, n * sizeof(float));
    pos_ += n * sizeof(float);
    return v;
  }
  // Reads `rows` × cols floats, cols from the file and at most `capacity`,
  // into the first columns of `*m` (sized rows × capacity), or past them
  // when `m` is null; returns cols.
  Eigen::Index GetColumns(Matrix* m, Eigen::Index rows, Eigen::Index capacity, const char* what) {
    const auto file_rows = Get<std::int64_t>();
    const auto cols = Get<std::int64_t>();
    if (file_rows != rows || cols < 0 || cols > capacity) Fail(std::string("replay buffer ") + what + " shape differs");
    const auto n = Get<std::uint64_t>();
    if (n != static_cast<std::uint64_t>(rows * cols)) Fail(std::string("replay buffer ") + what + " size differs");
    Need(n * sizeof(float));  // n <= rows * capacity: no wrap
    if (m != nullptr && n > 0) std::memcpy(m->data(), data_.data() + pos_, n * sizeof(float));
    pos_ += n * sizeof(float);
    return cols;
  }
  // Reads a vector of at most `capacity` floats into `data` (room for
  // `capacity`), or past it when `data` is null; returns its length.
  Eigen::Index GetEntries(float* data, Eigen::Index capacity, const char* what) {
    const auto n = Get<std::uint64_t>();
    if (n > static_cast<std::uint64_t>(capacity)) Fail(std::string("replay buffer ") + what + " size differs");
    Need(n * sizeof(float));  // n <= capacity: no wrap
    if (data != nullptr && n > 0) std::memcpy(data, data_.data() + pos_, n * sizeof(float));
    pos_ += n * sizeof(float);
    return static_cast<Eigen::Index>(n);
  }
  [[noreturn]] void Fail(const std::string& why) const {
    throw CheckpointError("checkpoint '" + path_ + "': " + why);
  }
  bool at_end() const { return pos_ == data_.size(); }

 private:
  void Need(std::uint64_t n) const {
    if (n > data_.size() - pos_) Fail("truncated");
  }
  const std::string& data_;
  std::string path_;
  std::size_t pos_ = 0;
};

// The payload's layout, stated once for both directions: Saver writes each
// field where it stands in the layout, Loader reads it back there. What only
// a load does (checking a field against the shape the trainer's config made,
// restoring a state through its owner's checks) is marked kLoading.
class Saver {
 public:
  static constexpr bool kLoading = false;
  template <typename T>
  void Value(const T& v) {
    w_.Put(v);
  }
  void Text(const std::string& s) { w_.PutString(s); }
  void Floats(const Vector& v) { w_.PutVector(v); }
  // The first `cols` columns of `m`.
  void Columns(const Matrix& m, Eigen::Index cols, Eigen::Index, Eigen::Index, const char*) { w_.PutColumns(m, cols); }
  // The first `n` entries of `v`.
  void Entries(const Vector& v, Eigen::Index n, Eigen::Index, const char*) {
    w_.PutFloats(v.data(), static_cast<std::uint64_t>(n));
  }
  const std::string& bytes() const { return w_.bytes(); }

 private:
  Writer w_;
};

class Loader {
 public:
  static constexpr bool kLoading = true;
  explicit Loader(Reader& r) : r_(r) {}
  template <typename T>
  void Value(T& v) {
    v = r_.Get<T>();
  }
  void Text(std::string& s) { s = r_.GetString(); }
  void Floats(Vector& v) { v = r_.GetVector(); }
  // Fills the first columns of `m` (sized rows × capacity, or empty to
  // read past them): as many as the file says, never more than the
  // capacity; they must be `n`.
  void Columns(Matrix& m, Eigen::Index n, Eigen::Index rows, Eigen::Index capacity, const char* what) {
    if (r_.GetColumns(m.size() > 0 ? &m : nullptr, rows, capacity, what) != n) {
      Fail(std::string("replay buffer ") + what + " size differs");
    }
  }
  // Fills the first `n` entries of `v` (sized capacity, or empty to read
  // past them); the file must hold exactly `n`, at most the capacity.
  void Entries(Vector& v, Eigen::Index n, Eigen::Index capacity, const char* what) {
    if (r_.GetEntries(v.size() > 0 ? v.data() : nullptr, capacity, what) != n) {
      Fail(std::string("replay buffer ") + what + " size differs");
    }
  }
  [[noreturn]] void Fail(const std::string& why) const { r_.Fail(why); }
  Reader& reader() { return r_; }

 private:
  Reader& r_;
};

template <typename Archive>
void VisitNet(Archive& a, Mlp& net, const char* what) {
  auto layers = static_cast<std::uint64_t>(net.sizes().size());
  a.Value(layers);
  std::vector<int> sizes;
  for (std::uint64_t i = 0; i < layers && (!Archive::kLoading || i < 64); ++i) {
    auto size = static_cast<std::int64_t>(Archive::kLoading ? 0 : net.sizes()[i]);
    a.Value(size);
    sizes.push_back(static_cast<int>(size));
  }
  if constexpr (Archive::kLoading) {
    if (sizes != net.sizes()) a.Fail(std::string(what) + ": network shape differs from the config's");
    Vector params;
    a.Floats(params);
    if (params.size() != net.num_params()) a.Fail(std::string(what) + ": parameter count differs");
    net.params() = params;
  } else {
    a.Floats(net.params());
  }
}

template <typename Archive>
void VisitAdam(Archive& a, Adam& adam, const char* what) {
  if constexpr (Archive::kLoading) {
    std::int64_t t = 0;
    Vector m, v;
    a.Value(t);
    a.Floats(m);
    a.Floats(v);
    try {
      adam.SetState(m, v, t);
    } catch (const std::exception& e) {
      a.Fail(std::string(what) + ": " + e.what());
    }
  } else {
    std::int64_t t = adam.t();
    a.Value(t);
    a.Floats(adam.m());
    a.Floats(adam.v());
  }
}

// A pair: its networks, optimisers, noise and replay buffer. Saving a
// policy (kind kPolicy) writes the buffer empty; loading with
// `restore_buffer` false reads and checks the buffer's part but leaves the
// pair's buffer as it is.
template <typename Archive>
void VisitPair(Archive& a, DdpgAgent& pair, const char* name, CheckpointKind kind, bool restore_buffer) {
  std::int64_t updates = pair.updates();
  a.Value(updates);
  if constexpr (Archive::kLoading) pair.set_updates(updates);
  VisitNet(a, pair.actor(), name);
  VisitNet(a, pair.actor_target(), name);
  for (int i = 0; i < 2; ++i) {
    VisitNet(a, pair.critic(i), name);
    VisitNet(a, pair.critic_target(i), name);
  }
  VisitAdam(a, pair.actor_optimizer(), name);
  VisitAdam(a, pair.critic_optimizer(0), name);
  VisitAdam(a, pair.critic_optimizer(1), name);
  if constexpr (Archive::kLoading) {
    Vector ou;
    a.Floats(ou);
    if (ou.size() != pair.ou_noise().state().size()) a.Fail(std::string(name) + ": noise size differs");
    pair.ou_noise().set_state(ou);
  } else {
    a.Floats(pair.ou_noise().state());
  }
  ReplayBuffer& buffer = pair.buffer();
  // Saving: the buffer's own storage (nothing of it for a policy), only
  // read. Loading: a storage of the buffer's capacity, filled from the file.
  ReplayBuffer::Storage loaded;
  ReplayBuffer::Storage& st = Archive::kLoading ? loaded : const_cast<ReplayBuffer::Storage&>(buffer.storage());
  // Allocated only to be restored: a policy's load reads past the buffer.
  if (Archive::kLoading && restore_buffer) {
    st.states = Matrix::Zero(buffer.state_size(), buffer.capacity());
    st.actions = Matrix::Zero(buffer.action_size(), buffer.capacity());
    st.rewards = Vector::Zero(buffer.capacity());
    st.terminals = Vector::Zero(buffer.capacity());
    st.next_states = Matrix::Zero(buffer.state_size(), buffer.capacity());
    st.discounts = Vector::Zero(buffer.capacity());
  }
  const bool full = Archive::kLoading || kind == CheckpointKind::kFull;
  std::int64_t head = full ? st.head : 0;
  std::int64_t size = full ? st.size : 0;
  a.Value(head);
  a.Value(size);
  if constexpr (Archive::kLoading) {
    st.head = head;
    st.size = size;
  }
  const Eigen::Index capacity = buffer.capacity();
  a.Columns(st.states, size, buffer.state_size(), capacity, "states");
  a.Columns(st.actions, size, buffer.action_size(), capacity, "actions");
  a.Entries(st.rewards, size, capacity, "rewards");
  a.Entries(st.terminals, size, capacity, "terminals");
  a.Columns(st.next_states, size, buffer.state_size(), capacity, "next states");
  a.Entries(st.discounts, size, capacity, "discounts");
  if constexpr (Archive::kLoading) {
    if (!restore_buffer) return;
    try {
      buffer.Restore(std::move(st));
    } catch (const std::exception& e) {
      a.Fail(std::string(name) + " replay buffer: " + e.what());
    }
  }
}

// Reads a file and checks its header and checksum; returns the payload.
std::string ReadPayload(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError("checkpoint '" + path + "': cannot open");
  // The largest a config can make (two buffers of 4 M transitions, their
  // networks) is well under this; a larger file is not read into memory.
  std::error_code error;
  const std::uintmax_t bytes = std::filesystem::file_size(path, error);
  if (!error && bytes > kMaxCheckpointBytes) {
    throw CheckpointError("checkpoint '" + path + "': " + std::to_string(bytes) + " bytes, beyond the " +
                          std::to_string(kMaxCheckpointBytes) + " any config can make");
  }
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

// The payload's first fields: its kind (0 full, 1 a policy, whose buffers
// are empty) and the training config's text.
template <typename Archive>
void VisitHead(Archive& a, std::uint32_t& kind_code, std::string& config_text) {
  a.Value(kind_code);
  a.Text(config_text);
}

// The payload: its head, the progress, the generator and the pairs. On load
// the progress is restored last, once everything has read.
template <typename Archive>
void VisitPayload(Archive& a, Trainer& trainer, std::string& config_text, CheckpointKind kind, bool restore_buffers) {
  auto kind_code = static_cast<std::uint32_t>(kind == CheckpointKind::kFull ? 0u : 1u);
  VisitHead(a, kind_code, config_text);
  auto stage = static_cast<std::int64_t>(trainer.stage());
  auto episodes = static_cast<std::int64_t>(trainer.episodes());
  auto stage_episodes = static_cast<std::int64_t>(trainer.stage_episodes());
  std::int64_t total_steps = trainer.total_steps();
  a.Value(stage);
  a.Value(episodes);
  a.Value(stage_episodes);
  a.Value(total_steps);
  auto endings = static_cast<std::uint64_t>(trainer.stage_endings().size());
  a.Value(endings);
  std::vector<StageEnding> stage_endings;
  for (std::uint64_t i = 0; i < endings && (!Archive::kLoading || i < 16); ++i) {
    std::string name = Archive::kLoading ? std::string() : util::NameOf(trainer.stage_endings()[i]);
    a.Text(name);
    if constexpr (Archive::kLoading) {
      const std::optional<StageEnding> why = util::ValueOf<StageEnding>(name);
      if (!why) a.Fail("unknown stage ending '" + name + "'");
      stage_endings.push_back(*why);
    }
  }
  if constexpr (Archive::kLoading) {
    std::string state;
    a.Text(state);
    std::istringstream rng(state);
    trainer.rng().Load(rng);
    if (!rng) a.Fail("generator state unreadable");
  } else {
    std::ostringstream rng;
    trainer.rng().Save(rng);
    std::string state = rng.str();
    a.Text(state);
  }
  VisitPair(a, trainer.pair1(), "pair1", kind, restore_buffers);
  VisitPair(a, trainer.pair2(), "pair2", kind, restore_buffers);
  if constexpr (Archive::kLoading) {
    if (!a.reader().at_end()) a.Fail("trailing bytes");
    trainer.RestoreProgress(static_cast<int>(stage), static_cast<int>(episodes), static_cast<int>(stage_episodes),
                            total_steps, stage_endings);
  }
}

// The payload of a checkpoint of `trainer`.
std::string EncodePayload(Trainer& trainer, const std::string& config_text, CheckpointKind kind) {
  Saver saver;
  std::string config = config_text;
  VisitPayload(saver, trainer, config, kind, false);
  return saver.bytes();
}

// Restores a payload into `trainer`; `where` names it in errors.
void DecodePayload(const std::string& payload, const std::string& where, Trainer& trainer, bool restore_buffers) {
  Reader r(payload, where);
  Loader loader(r);
  std::string config;  // read by ReadCheckpointConfig
  VisitPayload(loader, trainer, config, CheckpointKind::kFull, restore_buffers);
}

}  // namespace

void SaveCheckpoint(const std::string& path, Trainer& trainer, const std::string& config_text,
                    CheckpointKind kind) {
  const std::string payload = EncodePayload(trainer, config_text, kind);
  util::AtomicFile file(path);
  std::ostream& out = file.stream();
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
  Loader loader(r);
  std::uint32_t kind_code = 0;
  std::string config;
  VisitHead(loader, kind_code, config);
  return config;
}

void LoadCheckpoint(const std::string& path, Trainer& trainer) {
  DecodePayload(ReadPayload(path), path, trainer, true);
}

std::string SaveTrainerState(Trainer& trainer) { return EncodePayload(trainer, "", CheckpointKind::kPolicy); }

void RestoreTrainerState(const std::string& state, Trainer& trainer) {
  DecodePayload(state, "the trainer's saved state", trainer, false);
}


}  // namespace armtwin::agent
