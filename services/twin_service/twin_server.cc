#include "services/twin_service/twin_server.h"

#include <sys/prctl.h>
#include <time.h>

#include <cmath>
#include <sstream>

#include <spdlog/spdlog.h>

#include "services/dds/convert.h"

namespace armtwin::services {
namespace {

namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

// Commands beyond this multiple of τmax are absurd, not merely saturated.
constexpr double kAbsurdTorqueFactor = 10.0;
// How long a rejection or a missed deadline keeps the health "degraded".
constexpr auto kDegradedFor = std::chrono::seconds(5);

bool SameModel(const sim::ArmModel& a, const sim::ArmModel& b) {
  return a.link_length == b.link_length && a.link_mass == b.link_mass &&
         a.link_radius == b.link_radius && a.gravity == b.gravity && a.torque_limit == b.torque_limit &&
         a.position_min == b.position_min && a.position_max == b.position_max &&
         a.velocity_limit == b.velocity_limit && a.max_disturbance == b.max_disturbance &&
         a.viscous_friction == b.viscous_friction && a.mass_scale == b.mass_scale;
}

template <std::size_t N>
bool Finite(const std::array<double, N>& a) {
  for (double x : a) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

std::string Triple(const std::array<double, 3>& a) {
  std::ostringstream out;
  out << "(" << a[0] << ", " << a[1] << ", " << a[2] << ")";
  return out.str();
}

// Waking from a sleep takes tens to hundreds of microseconds on a shared
// VM; the last stretch before a deadline is spun instead, at the cost of
// that much CPU a period (2 % at 100 Hz, 15 % at 1 kHz).
constexpr auto kSpinBeforeDeadline = std::chrono::microseconds(150);

// Waits until `when` on CLOCK_MONOTONIC (steady_clock's clock on Linux):
// an absolute sleep (no drift) to shortly before, then a spin.
void SleepUntil(Clock::time_point when) {
  const auto wake = when - kSpinBeforeDeadline;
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

}  // namespace

TwinServer::TwinServer(const TwinServerOptions& options)
    : options_(options),
      participant_(options.domain, std::string(kTwinServiceName) + ":" + options.twin_id),
      commands_(participant_, kCommandTopic, "command_reader"),
      resets_(participant_, kResetTopic, "reset_reader"),
      disturbances_(participant_, kDisturbanceTopic, "disturbance_reader"),
      states_(participant_, kStateTopic, "state_writer"),
      statuses_(participant_, kStatusTopic, "status_writer"),
      twin_(std::make_unique<sim::OdeTwin>(options.model, options.config)),
      episode_model_(options.model),
      episode_config_(options.config),
      mode_(options.mode) {
  CheckId(options_.twin_id, "--twin");
  waitset_.attach_condition(commands_.condition());
  waitset_.attach_condition(resets_.condition());
  waitset_.attach_condition(disturbances_.condition());
  status_.twin_id(options_.twin_id);
  status_.service(kTwinServiceName);
  // Realtime starts running at once, from the hanging pose (episode 0).
  has_episode_ = (mode_ == msg::TWIN_MODE_REALTIME);
  last_rejection_time_ = Clock::now() - kDegradedFor;
  PublishStatus();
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
  waitset_.wait(active, ToDuration(std::chrono::milliseconds(100)));
  DrainDisturbances();
  DrainResets();
  if (mode_ == msg::TWIN_MODE_LOCKSTEP) DrainLockstepCommands();
  MaybePublishStatus();
}

void TwinServer::ServeRealtimeTick() {
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(episode_config_.control_period));
  if (!tick_started_) {
    // Linux lets a sleeping thread wake up to 50 µs late by default (timer
    // slack); at 1 kHz that is jitter, so ask for none.
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    next_tick_ = Clock::now() + period;
    tick_started_ = true;
    state_ready_ = AdvanceRealtime();
  }
  // The state integrated over the period that ends now is published now:
  // its timing does not depend on how long the integration took, and the
  // period used the command held at its start (causal zero-order hold).
  SleepUntil(next_tick_);
  if (state_ready_) PublishState();
  DrainDisturbances();
  if (DrainResets()) {
    // The reset published step 0; the clock restarts from it.
    tick_started_ = false;
    return;
  }
  state_ready_ = AdvanceRealtime();
  MaybePublishStatus();
  next_tick_ += period;
  const auto now = Clock::now();
  if (now > next_tick_) {
    // Overran the next period: count it, and skip the periods already gone
    // rather than bursting to catch up (the hold is on the wall clock).
    while (next_tick_ <= now) {
      status_.missed_deadlines(status_.missed_deadlines() + 1);
      next_tick_ += period;
    }
    last_rejection_time_ = now;
  }
}

bool TwinServer::AdvanceRealtime() {
  DrainRealtimeCommands();
  return Step(held_torque_);
}

void TwinServer::DrainDisturbances() {
  msg::Disturbance d;
  dds::SampleInfo info;
  while (disturbances_.Take(&d, &info)) {
    if (d.twin_id().to_string() != options_.twin_id) continue;
    const std::string id = d.disturbance_id().to_string();
    const std::int64_t stamp = info.source_timestamp.to_ns();
    status_.last_disturbance_id(id);
    if (d.cancel()) {
      if (id == "*") {
        cancel_all_before_ns_ = std::max(cancel_all_before_ns_, stamp);
        for (auto it = held_.begin(); it != held_.end();) {
          it = it->second.source_time_ns <= stamp ? held_.erase(it) : std::next(it);
        }
        spdlog::info("cancelled every disturbance published before this one");
      } else {
        held_.erase(id);
        spdlog::info("cancelled disturbance '{}'", id);
      }
      status_.disturbances_accepted(status_.disturbances_accepted() + 1);
      PublishStatus();
      continue;
    }
    if (stamp <= cancel_all_before_ns_) continue;  // cancelled before it arrived
    try {
      CheckId(id, "disturbance id");
      HeldDisturbance held;
      held.profile = ToProfile(d, twin_->state().step, episode_config_.control_period,
                               episode_model_.max_disturbance);
      held.source_time_ns = stamp;
      if (d.now()) held.episode = episode_;
      held_[id] = held;
      status_.disturbances_accepted(status_.disturbances_accepted() + 1);
      spdlog::info("disturbance '{}': {} {} steps [{}, {})", id, sim::ToString(held.profile.target),
                   sim::ToString(held.profile.shape), held.profile.start_step,
                   held.profile.end_step == sim::kOpenEnded ? std::string("end")
                                                            : std::to_string(held.profile.end_step));
      PublishStatus();
    } catch (const std::invalid_argument& e) {
      Reject("disturbance", e.what(), nullptr);
      status_.disturbances_rejected(status_.disturbances_rejected() + 1);
      PublishStatus();
    }
  }
}

bool TwinServer::DrainResets() {
  bool applied = false;
  msg::EpisodeReset reset;
  while (resets_.Take(&reset)) {
    if (reset.twin_id().to_string() != options_.twin_id) continue;
    const std::uint64_t before = status_.resets_accepted();
    ApplyReset(reset);
    applied = applied || status_.resets_accepted() > before;
  }
  return applied;
}

void TwinServer::ApplyReset(const msg::EpisodeReset& reset) {
  std::uint64_t rejected = status_.resets_rejected();
  auto reject = [&](const std::string& why) {
    Reject("reset for episode " + std::to_string(reset.episode()), why, &rejected);
    status_.resets_rejected(rejected);
    PublishStatus();
  };
  if (!Finite(reset.q0()) || !Finite(reset.qd0())) {
    return reject("q0 " + Triple(reset.q0()) + " or qd0 " + Triple(reset.qd0()) + " not finite");
  }
  if (reset.mode() != msg::TWIN_MODE_LOCKSTEP && reset.mode() != msg::TWIN_MODE_REALTIME) {
    return reject("unknown mode " + std::to_string(static_cast<int>(reset.mode())));
  }
  sim::TwinConfig config = options_.config;
  if (!std::isfinite(reset.control_period()) || reset.control_period() < 0.0) {
    return reject("control_period " + std::to_string(reset.control_period()) + " must be >= 0 (0: keep)");
  }
  if (reset.control_period() > 0.0) {
    config.control_period = reset.control_period();
    config.ode_step = std::min(config.ode_step, config.control_period);
  }
  sim::ArmModel model = options_.model;
  if (reset.use_model_options()) {
    model.mass_scale = ToVector(reset.mass_scale());
    model.viscous_friction = ToVector(reset.viscous_friction());
  }
  try {
    sim::Validate(config);
    sim::Validate(model);
  } catch (const std::invalid_argument& e) {
    return reject(e.what());
  }
  sim::TwinState start;
  start.q = ToVector(reset.q0());
  start.qd = ToVector(reset.qd0());
  if (const auto violation = sim::JointLimitViolation(model, start)) {
    return reject("initial state outside the joint limits: " + *violation);
  }
  if (!SameModel(model, twin_->model()) || config.control_period != twin_->config().control_period ||
      config.ode_step != twin_->config().ode_step) {
    twin_ = std::make_unique<sim::OdeTwin>(model, config);
  }
  episode_model_ = model;
  episode_config_ = config;
  twin_->Reset(start.q, start.qd);
  mode_ = reset.mode();
  episode_ = reset.episode();
  undisturbed_ = reset.undisturbed();
  has_episode_ = true;
  held_torque_.setZero();
  // `now` disturbances belonged to the previous episode.
  for (auto it = held_.begin(); it != held_.end();) {
    it = it->second.episode.has_value() ? held_.erase(it) : std::next(it);
  }
  status_.resets_accepted(status_.resets_accepted() + 1);
  PublishState();
  PublishStatus();
}

std::optional<std::string> TwinServer::CheckCommand(const msg::JointCommand& c, bool check_step) const {
  if (!has_episode_) return "no episode yet: send a reset first";
  if (!Finite(c.torque())) return "torque " + Triple(c.torque()) + " not finite";
  const sim::Vector3 tau = ToVector(c.torque());
  const sim::Vector3 bound = kAbsurdTorqueFactor * episode_model_.torque_limit;
  if ((tau.cwiseAbs().array() > bound.array()).any()) {
    std::ostringstream msg;
    msg << "torque " << Triple(c.torque()) << " beyond " << kAbsurdTorqueFactor << " x tau_max";
    return msg.str();
  }
  if (!check_step) return std::nullopt;
  if (c.episode() != episode_) {
    return "command for episode " + std::to_string(c.episode()) + ", the current one is " +
           std::to_string(episode_);
  }
  const std::int64_t expected = twin_->state().step;
  if (c.step() < expected) {
    return "duplicate or stale command for step " + std::to_string(c.step()) + " (expected " +
           std::to_string(expected) + ")";
  }
  if (c.step() > expected) {
    return "command for step " + std::to_string(c.step()) + " skips ahead (expected " +
           std::to_string(expected) + ")";
  }
  return std::nullopt;
}

void TwinServer::DrainLockstepCommands() {
  msg::JointCommand command;
  while (commands_.Take(&command)) {
    if (command.twin_id().to_string() != options_.twin_id) continue;
    std::uint64_t rejected = status_.commands_rejected();
    if (const auto why = CheckCommand(command, true)) {
      Reject("command (episode " + std::to_string(command.episode()) + ", step " +
                 std::to_string(command.step()) + ")",
             *why, &rejected);
      status_.commands_rejected(rejected);
      PublishStatus();
      continue;
    }
    status_.commands_accepted(status_.commands_accepted() + 1);
    if (Step(ToVector(command.torque()))) PublishState();
  }
}

void TwinServer::DrainRealtimeCommands() {
  msg::JointCommand command;
  while (commands_.Take(&command)) {
    if (command.twin_id().to_string() != options_.twin_id) continue;
    std::uint64_t rejected = status_.commands_rejected();
    if (const auto why = CheckCommand(command, false)) {
      Reject("command", *why, &rejected);
      status_.commands_rejected(rejected);
      PublishStatus();
      continue;
    }
    status_.commands_accepted(status_.commands_accepted() + 1);
    held_torque_ = ToVector(command.torque());
  }
}

bool TwinServer::Step(const sim::Vector3& torque) {
  const std::int64_t step = twin_->state().step;
  // In id order (the map's), as the in-process environment sums them.
  std::vector<sim::DisturbanceProfile> profiles;
  for (const auto& [id, held] : held_) {
    if (undisturbed_) break;
    if (!held.episode.has_value() || *held.episode == episode_) profiles.push_back(held.profile);
  }
  const sim::DisturbanceSum d = sim::SumDisturbances(profiles, step, episode_config_.control_period, episode_);
  sim::TwinInput input;
  input.torque = torque;
  input.joint_disturbance = d.joint_torque;
  input.wrench_WE = d.wrench_WE;
  try {
    twin_->Step(input);
  } catch (const std::exception& e) {
    std::uint64_t rejected = status_.commands_rejected();
    Reject("step " + std::to_string(step), e.what(), &rejected);
    status_.commands_rejected(rejected);
    PublishStatus();
    return false;
  }
  return true;
}

void TwinServer::PublishState() {
  const sim::TwinState& s = twin_->state();
  const msg::JointState message = ToStateMessage(options_.twin_id, episode_, s,
                                                 sim::JointLimitViolation(episode_model_, s).has_value(), mode_);
  // The twin restores its state rather than keep a non-finite one, so this
  // cannot fail; it guards the wire all the same.
  if (!AllFinite(message)) {
    spdlog::error("refusing to publish a non-finite state at step {}", s.step);
    return;
  }
  states_.Write(message);
}

void TwinServer::Reject(const std::string& what, const std::string& why, std::uint64_t* counter) {
  if (counter != nullptr) ++*counter;
  status_.rejections(status_.rejections() + 1);
  std::string text = what + ": " + why;
  if (text.size() > 500) text.resize(500);
  status_.last_rejection(text);
  last_rejection_time_ = Clock::now();
  spdlog::warn("rejected {}", text);
}

void TwinServer::PublishStatus() {
  const auto now = Clock::now();
  status_.health(now - last_rejection_time_ < kDegradedFor ? msg::HEALTH_DEGRADED : msg::HEALTH_OK);
  status_.mode(mode_);
  status_.episode(episode_);
  status_.step(twin_->state().step);
  status_.active_disturbances(static_cast<std::uint32_t>(held_.size()));
  statuses_.Write(status_);
  last_status_time_ = now;
}

void TwinServer::MaybePublishStatus() {
  if (Clock::now() - last_status_time_ >= options_.status_period) PublishStatus();
}

}  // namespace armtwin::services
