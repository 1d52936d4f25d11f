#include "services/twin_service/twin_server.h"

#include <sys/prctl.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <thread>


#include <spdlog/spdlog.h>

#include "services/protocol/convert.h"
#include "sim/id.h"
#include "util/text.h"

namespace armtwin::services {
namespace {

namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

// How long a rejection or a missed deadline keeps the health "degraded".
constexpr auto kDegradedFor = std::chrono::seconds(5);
// The held disturbances a status lists (the IDL's bound).
constexpr std::size_t kListedDisturbances = 16;
// At start: how long discovery is given to show another twin_service of
// this id, and how long one announced is given to publish its status.
constexpr auto kDiscoveryWait = std::chrono::milliseconds(300);
constexpr auto kAnnouncedTwinWait = std::chrono::seconds(2);
// Once running: how often it looks for another twin's status.
constexpr auto kConflictCheckEvery = std::chrono::milliseconds(100);

// Rejections publish the status at most this often; the latest one is
// published when the interval is over.
constexpr auto kRejectionStatusInterval = std::chrono::milliseconds(5);

// The log shows at most this many rejections a second (then a count).
constexpr auto kRejectionLogWindow = std::chrono::seconds(1);
constexpr int kRejectionsLoggedPerWindow = 20;

// How many of the episode's last commands a repeat is recognised for; an
// older duplicate is rejected as stale.
constexpr std::size_t kRepeatWindow = 1024;

// Waits until `when` on CLOCK_MONOTONIC (steady_clock's clock on Linux):
// an absolute sleep (no drift) to `wake_ahead` before, then a spin. Waking
// from a sleep takes tens to hundreds of microseconds on a shared VM; the
// spin costs that much CPU a period (150 us: 1.5 % at 100 Hz, 15 % at 1 kHz).
void SleepUntil(Clock::time_point when, Clock::duration wake_ahead) {
  const auto wake = when - wake_ahead;
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(wake.time_since_epoch()).count();
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  if (Clock::now() < wake) {
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
  while (Clock::now() < when) {
  }
}

// The wall-clock time in ns, the clock of DDS source and reception
// timestamps.
std::int64_t WallNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// The id the twin's readers filter on (none: they take every sample).
std::optional<std::string> OnlyThisTwin(const TwinServerOptions& options) {
  if (!options.content_filter) return std::nullopt;
  return options.twin_id;
}

}  // namespace

TwinServer::TwinServer(const TwinServerOptions& options)
    : options_(options),
      participant_(options.domain, std::string(kTwinServiceName) + ":" + options.twin_id),
      commands_(participant_, OnlyThisTwin(options)),
      resets_(participant_, OnlyThisTwin(options)),
      disturbances_(participant_, OnlyThisTwin(options)),
      states_(participant_),
      statuses_(participant_),
      session_(options.model, options.config),
      mode_(options.mode) {
  sim::CheckId(options_.twin_id, "--twin");
  waitset_.attach_condition(commands_.condition());
  waitset_.attach_condition(resets_.condition());
  waitset_.attach_condition(disturbances_.condition());
  status_.twin_id(options_.twin_id);
  status_.service(kTwinServiceName);
  sim::Validate(options_.config);
  try {
    own_statuses_.emplace(participant_, OnlyThisTwin(options));
  } catch (const AccessDenied& e) {
    // Files made before the twin read the status topic: it runs, blind to
    // a second twin under its id.
    spdlog::warn("{}: another twin_service under this id cannot be detected (scripts/make-pki.sh --renew makes "
                 "files whose twin role reads armtwin/status)",
                 e.what());
  }
  RefuseASecondTwin();
  // Realtime starts running at once, from the hanging pose (episode 0).
  if (mode_ == msg::TWIN_MODE_REALTIME) session_.Reset(sim::EpisodeStart{});
  last_rejection_time_ = Clock::now() - kDegradedFor;
  PublishStatus();
}

std::optional<std::string> TwinServer::OtherTwin(const msg::ServiceStatus& status, const dds::SampleInfo& info) const {
  if (status.twin_id().to_string() != options_.twin_id || status.service().to_string() != kTwinServiceName ||
      participant_.IsOwn(info.publication_handle)) {
    return std::nullopt;
  }
  const std::string name = participant_.PeerName(info.publication_handle);
  return name.empty() ? std::string("of unknown name") : "'" + util::Printable(name, 64) + "'";
}

void TwinServer::RefuseASecondTwin() {
  if (!own_statuses_) return;
  const std::string name = std::string(kTwinServiceName) + ":" + options_.twin_id;
  const auto start = Clock::now();
  auto deadline = start + kDiscoveryWait;
  bool announced = false;
  msg::ServiceStatus status;
  dds::SampleInfo info;
  while (true) {
    while (own_statuses_->Take(&status, &info)) {
      if (const auto other = OtherTwin(status, info)) {
        throw std::runtime_error("another twin_service already serves twin '" + options_.twin_id +
                                 "' on DDS domain " + std::to_string(options_.domain) + " (participant " + *other +
                                 "): two twins under one id cannot be told apart by any client; stop that one, "
                                 "or give this one another --twin");
      }
    }
    const auto now = Clock::now();
    if (!announced && participant_.PeersNamed(name) > 0) {
      // Its status comes within a few hundred ms if it is alive.
      announced = true;
      deadline = std::max(deadline, now + kAnnouncedTwinWait);
    }
    if (now >= deadline) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

void TwinServer::WatchForAnotherTwin() {
  // Another twin's status comes at most once a second: a look every
  // kConflictCheckEvery keeps the DDS take out of most realtime periods.
  const auto now = Clock::now();
  if (!own_statuses_ || now - last_conflict_check_ < kConflictCheckEvery) return;
  last_conflict_check_ = now;
  if (conflict_ && !own_statuses_->MatchedWithParticipantOf(conflict_writer_)) {
    spdlog::info("the other twin_service (participant {}) that published as twin '{}' is gone", *conflict_,
                 options_.twin_id);
    conflict_.reset();
    PublishStatus();
  }
  msg::ServiceStatus status;
  dds::SampleInfo info;
  while (own_statuses_->Take(&status, &info)) {
    const auto other = OtherTwin(status, info);
    if (!other || conflict_) continue;
    conflict_ = *other;
    conflict_writer_ = info.publication_handle;
    const std::string text = "another twin_service (participant " + *other + ") publishes as twin '" +
                             options_.twin_id + "' on this domain: no client can tell the two apart";
    spdlog::error("{}", text);
    status_.last_rejection(text);
    ++status_.rejections();
    PublishStatus();
  }
}

void TwinServer::Run(const std::atomic<bool>& stop) {
  while (!stop.load()) {
    if (mode_ == msg::TWIN_MODE_REALTIME) {
      ServeRealtimeTick();
    } else {
      tick_started_ = false;
      ServeLockstepOnce();
    }
  }
  PublishStatus();
}

void TwinServer::ServeLockstepOnce() {
  dds::ConditionSeq active;
  waitset_.wait(active, ToDuration(status_pending_ ? kRejectionStatusInterval : std::chrono::milliseconds(100)));
  DrainDisturbances();
  DrainResets();
  if (mode_ == msg::TWIN_MODE_LOCKSTEP) DrainCommands();
  MaybePublishStatus();
}

void TwinServer::ServeRealtimeTick() {
  const sim::RealtimeSettings& rt = options_.config.realtime;
  // The period is validated to at least 1e-4 s (sim::TwinConfig); the floor
  // keeps the clock arithmetic below sound whatever reaches it.
  const auto period = std::max<Clock::duration>(
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(session_.config().control_period)),
      std::chrono::microseconds(100));
  const auto to_deadline = std::chrono::duration_cast<Clock::duration>(period * rt.command_deadline);
  const auto wake_ahead =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(rt.wake_ahead));
  if (!tick_started_) {
    // Linux lets a sleeping thread wake up to 50 us late by default (timer
    // slack); at 1 kHz that is jitter, so ask for none.
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    // The current state (a reset's step 0, just written) begins a period now.
    tick_ = Clock::now();
    tick_started_ = true;
  }
  // The command deadline: the command answering the state written at tick_
  // is taken now, and acts over the whole period in simulated time, as a
  // drive in cyclic synchronous mode latches its set-point; a later one
  // waits for the next period (this one holds the older command: stale).
  SleepUntil(tick_ + to_deadline, wake_ahead);
  DrainDisturbances();
  if (DrainResets()) {
    // The reset published step 0; the clock restarts from it.
    tick_started_ = false;
    return;
  }
  const bool ready = AdvanceRealtime();
  MaybePublishStatus();
  // The state is published at the period's end, whenever the integration
  // finished: its timing does not depend on how long that took.
  auto publish_at = tick_ + period;
  const auto now = Clock::now();
  if (now > publish_at) {
    // Overran the period: count the periods gone and skip them rather than
    // burst to catch up (the hold is on the wall clock).
    // Counted, not looped: a period's count cannot spin however short.
    const auto missed = (now - publish_at) / period + 1;
    status_.missed_deadlines() += static_cast<std::uint64_t>(missed);
    publish_at += missed * period;
    if (Driven()) last_rejection_time_ = now;
  }
  SleepUntil(publish_at, wake_ahead);
  if (ready) PublishState();
  tick_ = publish_at;
}

bool TwinServer::AdvanceRealtime() {
  DrainCommands();
  const std::int64_t step = session_.state().step;
  // Fresh when the command held answers the state that begins this period.
  sim::CommandTiming timing = held_command_;
  timing.stale = Driven() && held_command_.step != step;
  // Before the first command of an episode the twin goes on applying what
  // it applied: the torque holding the start (sim::TwinConfig::start_held).
  const sim::Vector3 torque = held_command_.step < 0 ? session_.state().applied_torque : held_torque_;
  if (!Step(torque)) return false;
  last_command_ = timing;
  if (timing.stale) ++status_.stale_periods();
  return true;
}

bool TwinServer::Driven() const {
  if (held_command_.step < 0) return false;
  const double period = session_.config().control_period;
  const auto within = std::max<std::int64_t>(10, std::llround(1.0 / period));
  return session_.state().step - held_command_.step <= within;
}

double TwinServer::LatencyOf(const msg::JointCommand& command, const dds::SampleInfo& info) const {
  if (!session_.has_episode() || command.episode() != session_.episode() || command.step() < 0) return -1.0;
  const WrittenState& written = written_[static_cast<std::size_t>(command.step()) % written_.size()];
  if (written.step != command.step()) return -1.0;
  // Fast DDS stamps each sample as it arrives; without a stamp, the time
  // the twin takes it (later: the latency is then an upper bound).
  const std::int64_t received = info.reception_timestamp.to_ns() > 0 ? info.reception_timestamp.to_ns() : WallNs();
  return static_cast<double>(received - written.ns) * 1e-9;
}

void TwinServer::DrainDisturbances() {
  // Samples the reader could not take at all (a resource limit: they may be
  // for any twin of the domain, since the reader hears them all) are
  // reported, never lost in silence.
  if (const std::string lost = disturbances_.Rejections(); !lost.empty()) {
    Reject("disturbance", lost, status_.disturbances_rejected());
  }
  msg::Disturbance d;
  dds::SampleInfo info;
  while (disturbances_.Take(&d, &info)) {
    // The content filter keeps other twins' samples out; this compare is
    // for the samples it lets through unread (another vendor's encoding)
    // and for --no-content-filter.
    if (d.twin_id().to_string() != options_.twin_id) continue;
    const std::string id = d.disturbance_id().to_string();
    const std::int64_t stamp = info.source_timestamp.to_ns();
    // The status names the sample it answers, but never echoes an id that
    // is not one: it may be any bytes, and every client reads the status.
    const bool named = sim::IsValidId(id) || (d.cancel() && id == "*");
    status_.last_disturbance_id(named ? id : sim::kInvalidIdMark);
    if (d.cancel()) {
      try {
        sim::CheckId(id, "disturbance id", true);
        CheckCancel(d);
      } catch (const std::invalid_argument& e) {
        Reject("disturbance", e.what(), status_.disturbances_rejected());
        continue;
      }
      // A cancel of an id not held is acknowledged all the same: it may be
      // the durable record of a disturbance cancelled before this twin
      // started, which the topic delivers to a late twin.
      if (id == "*") {
        session_.CancelAllBefore(stamp);
        spdlog::info("cancelled every disturbance published before this one");
      } else {
        session_.Cancel(id);
        spdlog::info("cancelled disturbance '{}'", id);
      }
      ++status_.disturbances_accepted();
      PublishStatus();
      continue;
    }
    if (session_.CancelledBefore(stamp)) continue;  // cancelled before it arrived
    try {
      sim::CheckId(id, "disturbance id");
      const sim::DisturbanceProfile profile =
          ToProfile(d, session_.state().step, session_.config().control_period, session_.model().max_disturbance);
      session_.Hold(id, profile, d.now(), stamp);
      publishers_[id] = participant_.PeerName(info.publication_handle);
      ++status_.disturbances_accepted();
      spdlog::info("disturbance '{}': {} {} steps [{}, {})", id, util::NameOf(profile.target),
                   util::NameOf(profile.shape), profile.start_step,
                   profile.end_step == sim::kOpenEnded ? std::string("end") : std::to_string(profile.end_step));
      PublishStatus();
    } catch (const std::invalid_argument& e) {
      Reject("disturbance", e.what(), status_.disturbances_rejected());
    }
  }
}

bool TwinServer::DrainResets() {
  bool applied = false;
  if (const std::string lost = resets_.Rejections(); !lost.empty()) {
    Reject("reset", lost, status_.resets_rejected());
  }
  msg::EpisodeReset reset;
  dds::SampleInfo info;
  while (resets_.Take(&reset, &info)) {
    if (reset.twin_id().to_string() != options_.twin_id) continue;
    if (IsRepeatedReset(reset, info)) {
      // The client did not hear the state that answered it; nothing changes.
      if (mode_ == msg::TWIN_MODE_LOCKSTEP) PublishState();
      continue;
    }
    const std::uint64_t before = status_.resets_accepted();
    ApplyReset(reset, info);
    applied = applied || status_.resets_accepted() > before;
  }
  return applied;
}

bool TwinServer::IsRepeatedReset(const msg::EpisodeReset& reset, const dds::SampleInfo& info) const {
  if (!episode_reset_ || !(reset == *episode_reset_)) return false;
  if (!SameParticipant(info.publication_handle, episode_reset_writer_)) return false;
  // Written after the client's first command of the episode: a restart.
  return !first_command_ns_ || info.source_timestamp.to_ns() < *first_command_ns_;
}

bool TwinServer::IsRepeatedCommand(const msg::JointCommand& command) const {
  if (!session_.has_episode() || command.episode() != session_.episode()) return false;
  const std::int64_t step = command.step();
  // applied_ ends at the current step: its first entry is that many before.
  const std::int64_t first = session_.state().step - static_cast<std::int64_t>(applied_.size());
  if (step < first || step >= session_.state().step) return false;
  return applied_[static_cast<std::size_t>(step - first)] == ToVector(command.torque());
}

void TwinServer::ApplyReset(const msg::EpisodeReset& reset, const dds::SampleInfo& info) {
  const std::string what = "reset for episode " + std::to_string(reset.episode());
  if (reset.mode() != msg::TWIN_MODE_LOCKSTEP && reset.mode() != msg::TWIN_MODE_REALTIME) {
    return Reject(what, "unknown mode " + std::to_string(static_cast<int>(reset.mode())),
                  status_.resets_rejected());
  }
  sim::EpisodeStart start;
  start.episode = reset.episode();
  start.q0 = ToVector(reset.q0());
  start.qd0 = ToVector(reset.qd0());
  start.undisturbed = reset.undisturbed();
  start.undisturbed_except.assign(reset.undisturbed_except().begin(), reset.undisturbed_except().end());
  start.control_period = reset.control_period();
  if (!reset.use_model_options()) {
    const auto zero = [](const std::array<double, 3>& a) { return a[0] == 0.0 && a[1] == 0.0 && a[2] == 0.0; };
    if (!zero(reset.mass_scale()) || !zero(reset.viscous_friction())) {
      return Reject(what, "mass_scale and viscous_friction must be 0 unless use_model_options (they would not apply)",
                    status_.resets_rejected());
    }
  } else {
    start.model_options = sim::ModelOptions{ToVector(reset.mass_scale()), ToVector(reset.viscous_friction())};
  }
  if (reset.use_command_delay()) {
    start.command_delay = reset.command_delay();
  } else if (reset.command_delay() != 0.0) {
    return Reject(what, "command_delay must be 0 unless use_command_delay (it would not apply)",
                  status_.resets_rejected());
  }
  try {
    session_.Reset(start);
  } catch (const std::invalid_argument& e) {
    return Reject(what, e.what(), status_.resets_rejected());
  }
  mode_ = reset.mode();
  held_torque_.setZero();
  held_command_ = {};
  last_command_ = {};
  for (WrittenState& w : written_) w = {};
  episode_reset_ = reset;
  episode_reset_writer_ = info.publication_handle;
  first_command_ns_.reset();
  applied_.clear();
  ++status_.resets_accepted();
  PublishState();
  PublishStatus();
}

void TwinServer::DrainCommands() {
  const bool lockstep = mode_ == msg::TWIN_MODE_LOCKSTEP;
  if (const std::string lost = commands_.Rejections(); !lost.empty()) {
    Reject("command", lost, status_.commands_rejected());
  }
  msg::JointCommand command;
  dds::SampleInfo info;
  while (commands_.Take(&command, &info)) {
    if (command.twin_id().to_string() != options_.twin_id) continue;
    if (lockstep && IsRepeatedCommand(command)) {
      // The client did not hear the state it produced: say it again. An
      // older repeat (a late copy) was answered already.
      if (command.step() + 1 == session_.state().step) PublishState();
      continue;
    }
    const sim::Vector3 torque = ToVector(command.torque());
    try {
      session_.CheckTorque(torque);
      if (lockstep) session_.CheckLockstepOrder(command.episode(), command.step());
    } catch (const std::invalid_argument& e) {
      const std::string what = lockstep ? "command (episode " + std::to_string(command.episode()) + ", step " +
                                              std::to_string(command.step()) + ")"
                                        : std::string("command");
      Reject(what, e.what(), status_.commands_rejected());
      continue;
    }
    ++status_.commands_accepted();
    if (!first_command_ns_ && episode_reset_ && SameParticipant(info.publication_handle, episode_reset_writer_)) {
      first_command_ns_ = info.source_timestamp.to_ns();
    }
    const double latency = LatencyOf(command, info);
    const bool this_episode = session_.has_episode() && command.episode() == session_.episode();
    const sim::CommandTiming timing{this_episode ? command.step() : -1, latency, false};
    if (!lockstep) {
      held_torque_ = torque;
      held_command_ = timing;
    } else if (Step(torque)) {
      last_command_ = timing;
      applied_.push_back(torque);
      if (applied_.size() > kRepeatWindow) applied_.pop_front();
      PublishState();
    }
  }
}

bool TwinServer::Step(const sim::Vector3& torque) {
  const std::int64_t step = session_.state().step;
  try {
    session_.Step(torque);
  } catch (const std::exception& e) {
    Reject("step " + std::to_string(step), e.what(), status_.commands_rejected());
    return false;
  }
  return true;
}

void TwinServer::PublishState() {
  sim::TwinState s = session_.state();
  s.command = s.step > 0 ? last_command_ : sim::CommandTiming{};
  const msg::JointState message = ToStateMessage(options_.twin_id, session_.episode(), s,
                                                 sim::JointLimitViolation(session_.model(), s).has_value(), mode_);
  // The twin restores its state rather than keep a non-finite one, so this
  // cannot fail; it guards the wire all the same.
  if (!AllFinite(message)) {
    spdlog::error("refusing to publish a non-finite state at step {}", s.step);
    return;
  }
  // The first write of a step is the one a command's latency counts from
  // (a lockstep repeat writes it again).
  WrittenState& written = written_[static_cast<std::size_t>(s.step) % written_.size()];
  if (written.step != s.step) written = {s.step, WallNs()};
  states_.Write(message);
}

void TwinServer::Reject(const std::string& what, const std::string& why, std::uint64_t& counter) {
  ++counter;
  ++status_.rejections();
  std::string text = what + ": " + why;
  if (text.size() > 500) text.resize(500);
  status_.last_rejection(text);
  last_rejection_time_ = Clock::now();
  LogRejection(text);
  if (last_rejection_time_ - last_status_time_ >= kRejectionStatusInterval) {
    PublishStatus();
  } else {
    status_pending_ = true;
  }
}

void TwinServer::LogRejection(const std::string& text) {
  const auto now = Clock::now();
  if (now - log_window_start_ >= kRejectionLogWindow) {
    if (unlogged_rejections_ > 0) {
      spdlog::warn("... and {} more rejected inputs (the log shows at most {} a second; the status counts all)",
                   unlogged_rejections_, kRejectionsLoggedPerWindow);
    }
    log_window_start_ = now;
    logged_rejections_ = 0;
    unlogged_rejections_ = 0;
  }
  if (logged_rejections_ < kRejectionsLoggedPerWindow) {
    ++logged_rejections_;
    spdlog::warn("rejected {}", text);
  } else {
    ++unlogged_rejections_;
  }
}

void TwinServer::PublishStatus() {
  const auto now = Clock::now();
  status_.health(conflict_ ? msg::HEALTH_ERROR
                 : now - last_rejection_time_ < kDegradedFor ? msg::HEALTH_DEGRADED
                                                            : msg::HEALTH_OK);
  status_.mode(mode_);
  status_.episode(session_.episode());
  status_.step(session_.state().step);
  status_.active_disturbances(static_cast<std::uint32_t>(session_.held_disturbances()));
  // What it holds, and from whom: a client can tell loads it brought from
  // loads left by others (an evaluation records both).
  std::vector<msg::HeldDisturbance> held;
  for (const sim::TwinSession::HeldDisturbance& h : session_.HeldNow()) {
    if (held.size() == kListedDisturbances) break;
    msg::HeldDisturbance entry;
    entry.profile(ToDisturbanceMessage(options_.twin_id, h.id, h.profile));
    entry.this_episode_only(h.this_episode_only);
    const auto from = publishers_.find(h.id);
    entry.publisher(from == publishers_.end() ? std::string() : util::Printable(from->second, 60));
    held.push_back(entry);
  }
  status_.held_disturbances(held);
  statuses_.Write(status_);
  last_status_time_ = now;
  status_pending_ = false;
}

void TwinServer::MaybePublishStatus() {
  WatchForAnotherTwin();
  const auto since = Clock::now() - last_status_time_;
  if (since >= options_.status_period || (status_pending_ && since >= kRejectionStatusInterval)) PublishStatus();
}

}  // namespace armtwin::services
