#include "agent/trainer.h"

#include <cmath>
#include <optional>
#include <stdexcept>

namespace armtwin::agent {
namespace {

using Clock = std::chrono::steady_clock;

void ValidateStage(const StageConfig& s, const std::string& key) {
  if (s.trajectory.empty()) throw std::invalid_argument(key + ".trajectory: required");
  if (!std::isfinite(s.threshold) || s.threshold <= 0.0) {
    throw std::invalid_argument(key + ".threshold: must be > 0 m, got " + std::to_string(s.threshold));
  }
  if (s.evaluate_every < 0) throw std::invalid_argument(key + ".evaluate_every: must be >= 0 (0: judge training episodes)");
  if (s.points < 0) throw std::invalid_argument(key + ".points: must be >= 0 (0: the default)");
  if (s.max_episodes < 1) {
    throw std::invalid_argument(key + ".max_episodes: must be >= 1, got " + std::to_string(s.max_episodes));
  }
}

}  // namespace

void Validate(const TrainingConfig& c) {
  if (c.mode != "sequential" && c.mode != "joint") {
    throw std::invalid_argument("mode: must be sequential or joint, got '" + c.mode + "'");
  }
  Validate(c.task);
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(c.action_scale(i)) || c.action_scale(i) <= 0.0) {
      throw std::invalid_argument("task.action_scale[" + std::to_string(i) + "]: must be > 0 N*m, got " +
                                  std::to_string(c.action_scale(i)));
    }
  }
  for (int i = 0; i < 3; ++i) {
    const double k = c.action_linear_fraction(i);
    if (!std::isfinite(k) || k <= 0.0 || k > 1.0) {
      throw std::invalid_argument("task.action_linear_fraction[" + std::to_string(i) + "]: must be in (0, 1], got " +
                                  std::to_string(k));
    }
  }
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(c.termination_error(i)) || c.termination_error(i) < 0.0) {
      throw std::invalid_argument("task.termination_error[" + std::to_string(i) + "]: must be >= 0 rad, got " +
                                  std::to_string(c.termination_error(i)));
    }
  }
  Validate(c.pair1, "pair1");
  Validate(c.pair2, "pair2");
  ValidateStage(c.stage1, "stage1");
  ValidateStage(c.stage2, "stage2");
  if (c.checkpoint_every < 1) throw std::invalid_argument("checkpoint_every: must be >= 1");
}

Trainer::Trainer(const TrainingConfig& config, const sim::ArmModel& model, Environment& env)
    : config_(config), model_(model), env_(env), rng_(config.seed) {
  Validate(config_);
  for (int i = 0; i < 3; ++i) {
    if (config_.action_scale(i) > model_.torque_limit(i)) {
      throw std::invalid_argument("task.action_scale[" + std::to_string(i) + "] = " +
                                  std::to_string(config_.action_scale(i)) + " exceeds the arm's torque limit " +
                                  std::to_string(model_.torque_limit(i)));
    }
  }
  auto make = [&](const StageConfig& stage) {
    sim::TrajectoryOptions options;
    options.control_period = env_.control_period();
    options.points = stage.points;
    return std::make_unique<sim::Trajectory>(sim::MakeTrajectory(model_, stage.trajectory, options));
  };
  trajectory1_ = make(config_.stage1);
  trajectory2_ = make(config_.stage2);
  const TrackingTask probe(config_.task, *trajectory1_);
  const Vector scale1 = Vector{{static_cast<float>(config_.action_scale(1)), static_cast<float>(config_.action_scale(2))}};
  const Vector scale2 = Vector{{static_cast<float>(config_.action_scale(0))}};
  pair1_ = std::make_unique<DdpgAgent>(probe.state1_size(), 2, scale1, config_.pair1, rng_);
  pair2_ = std::make_unique<DdpgAgent>(probe.state2_size(), 1, scale2, config_.pair2, rng_);
  if (config_.mode == "joint") {
    stage_ = 2;
    stage_endings_.push_back("skipped (joint mode)");
  }
}

std::optional<sim::LimitViolation> Trainer::TrackingFailure(const sim::Vector3& joint_error) const {
  for (int i = 0; i < 3; ++i) {
    const double bound = config_.termination_error(i);
    if (bound > 0.0 && std::abs(joint_error(i)) > bound) {
      return sim::LimitViolation{i, "joint " + std::to_string(i + 1) + " error " + std::to_string(joint_error(i)) +
                                        " rad beyond task.termination_error " + std::to_string(bound)};
    }
  }
  return std::nullopt;
}

const sim::Trajectory& Trainer::StageTrajectory(int stage) const {
  return stage == 1 ? *trajectory1_ : *trajectory2_;
}

void Trainer::RestoreProgress(int stage, int episodes, int stage_episodes, std::int64_t total_steps,
                              std::vector<std::string> stage_endings) {
  stage_ = stage;
  episodes_ = episodes;
  stage_episodes_ = stage_episodes;
  total_steps_ = total_steps;
  stage_endings_ = std::move(stage_endings);
}

EpisodeReport Trainer::TrainEpisode() {
  if (finished()) throw std::logic_error("training has finished");
  const int stage = stage_;
  ++episodes_;
  ++stage_episodes_;
  EpisodeReport report = RunEpisode(StageTrajectory(stage), stage == 2);
  report.stage = stage;
  report.episode = episodes_;
  report.stage_episode = stage_episodes_;
  const StageConfig& sc = stage == 1 ? config_.stage1 : config_.stage2;
  bool reached = !report.terminated && report.position_rmse < sc.threshold;
  if (sc.evaluate_every > 0) {
    reached = false;
    if (stage_episodes_ % sc.evaluate_every == 0) {
      EpisodeStart start;
      start.episode = EvaluationEpisodeId();
      start.undisturbed = sc.evaluate_undisturbed;
      const EpisodeReport check =
          RunEvaluation(env_, model_, config_.task, StageTrajectory(stage), start, PolicyActor(stage == 2));
      report.evaluation_rmse = check.position_rmse;
      report.evaluation_steps = check.steps;
      report.evaluation_terminated = check.terminated;
      reached = !check.terminated && check.position_rmse < sc.threshold;
    }
  }
  if (reached || stage_episodes_ >= sc.max_episodes) {
    stage_endings_.push_back(reached ? "threshold" : "episode limit");
    ++stage_;
    stage_episodes_ = 0;
  }
  return report;
}

EpisodeReport Trainer::Evaluate(const sim::Trajectory& trajectory,
                                const std::function<void(const TraceRow&)>& trace, EpisodeStart start) {
  start.episode = EvaluationEpisodeId();
  return RunEvaluation(env_, model_, config_.task, trajectory, start, PolicyActor(true), trace);
}

std::uint32_t Trainer::EvaluationEpisodeId() const {
  return sim::kEvaluationEpisodeBase + static_cast<std::uint32_t>(episodes_);
}

Actor Trainer::PolicyActor(bool pair2_acts) {
  return [this, pair2_acts](const TrackingTask& task, const sim::TwinState&) {
    const Vector a1 = pair1_->Act(task.state1(), false, rng_);
    const float a2 = pair2_acts ? pair2_->Act(task.state2(), false, rng_)(0) : 0.0f;
    return ShapedTorque(config_, sim::Vector3(a2, a1(0), a1(1)));
  };
}

sim::Vector3 ShapedTorque(const TrainingConfig& config, const sim::Vector3& actor_output) {
  sim::Vector3 torque = actor_output;
  for (int i = 0; i < 3; ++i) {
    const double k = config.action_linear_fraction(i);
    if (k == 1.0) continue;  // linear: the actor's output as it is, bit for bit
    const double s = config.action_scale(i);
    const double u = torque(i) / s;
    torque(i) = s * u * (k + (1.0 - k) * u * u);
  }
  return torque;
}

EpisodeReport Trainer::RunEpisode(const sim::Trajectory& trajectory, bool pair2_acts) {
  const auto start_time = Clock::now();
  TrackingTask task(config_.task, trajectory);
  EpisodeStart start;
  start.episode = static_cast<std::uint32_t>(episodes_);
  sim::TwinState state = env_.Reset(StartOf(trajectory, start));
  task.Begin(state);
  pair1_->BeginEpisode();
  pair2_->BeginEpisode();
  EpisodeReport report;
  const Rewards worst = WorstRewards(config_.task.reward, model_.link_length(1) + model_.link_length(2));
  Vector a2 = Vector::Zero(1);
  while (!task.done()) {
    const Vector s1 = task.state1();
    const Vector s2 = task.state2();
    const Vector a1 = pair1_->Act(s1, true, rng_);
    if (pair2_acts) a2 = pair2_->Act(s2, true, rng_);
    env_.Send(ShapedTorque(config_, sim::Vector3(a2(0), a1(0), a1(1))));
    // The updates need only the replay buffer, not the new state: they run
    // while the twin integrates the period (and, over DDS, while the state
    // travels back), so the round trip hides behind them. Each update thus
    // samples the transitions up to the previous step.
    pair1_->Train(rng_);
    if (pair2_acts) pair2_->Train(rng_);
    state = env_.Receive();
    const Rewards r = task.Advance(state);
    std::optional<sim::LimitViolation> violation = sim::FindJointLimitViolation(model_, state);
    if (!violation) violation = TrackingFailure(task.joint_error());
    const bool terminal = violation.has_value();
    // Each pair answers for its own joints: a limit of joint 2 or 3 is
    // pair 1's terminal state, one of joint 1 pair 2's. For the other pair
    // the episode is only cut short (bootstrapped like a time limit); charged
    // for a failure it cannot cause, it learns from noise.
    const bool terminal1 = terminal && violation->joint != 0;
    const bool terminal2 = terminal && violation->joint == 0;
    const bool end = terminal || task.done();
    // A failed episode must not look better than a long one that keeps
    // paying negative rewards: the terminal transition is charged the
    // worst per-step reward for ever after, r_min γ / (1 − γ). (r2's
    // position term is unclipped, so its r_min includes the largest tip
    // error the arm's reach allows; without it, pair 2 learns to end bad
    // episodes early by spinning the base onto its limit.)
    const double penalty1 = terminal1 ? worst.r1 * config_.pair1.gamma / (1.0 - config_.pair1.gamma) : 0.0;
    const double penalty2 = terminal2 ? worst.r2 * config_.pair2.gamma / (1.0 - config_.pair2.gamma) : 0.0;
    pair1_->Observe(s1, a1, config_.pair1.reward_scale * (r.r1 + penalty1), task.state1(), terminal1, end);
    if (pair2_acts) {
      pair2_->Observe(s2, a2, config_.pair2.reward_scale * (r.r2 + penalty2), task.state2(), terminal2, end);
    }
    ++report.steps;
    if (terminal) {
      report.terminated = true;
      report.termination = "step " + std::to_string(state.step) + ": " + violation->message;
      break;
    }
  }
  total_steps_ += report.steps;
  report.total_steps = total_steps_;
  Summarise(task, start_time, &report);
  return report;
}

}  // namespace armtwin::agent
