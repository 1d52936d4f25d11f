#include "agent/trainer.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace armtwin::agent {
namespace {

using Clock = std::chrono::steady_clock;

// Episode ids of a check's further paths: the check's id plus i times this.
constexpr std::uint32_t kCheckPathIdStride = 10000000;
// At most this many check_trajectories (their ids stay within uint32).
constexpr std::size_t kMaxCheckPaths = 100;

}  // namespace

void Validate(const TrainingConfig& c) {
  sim::ValidateFields(c, "");
  if (c.action_increment(0) > 0.0) {
    throw std::invalid_argument("task.action_increment[0] must be 0: joint 1's pair does not see its torque");
  }
  if (!c.task.observation.actor_torque && !c.task.observation.load) {
    throw std::invalid_argument(
        "task.observation.actor_torque: false needs task.observation.load: true (it hides the load block's torques "
        "from pair 1's actor)");
  }
  for (const StageConfig* stage : {&c.stage1, &c.stage2}) {
    std::size_t paths = 0;
    for (const std::string& name : stage->check_trajectories) paths += sim::ExpandTrajectoryName(name).size();
    if (paths > kMaxCheckPaths) {
      throw std::invalid_argument("stage" + std::string(stage == &c.stage1 ? "1" : "2") +
                                  ".check_trajectories: at most " + std::to_string(kMaxCheckPaths) + " paths, got " +
                                  std::to_string(paths));
    }
  }
  for (int i = 1; i < 3; ++i) {
    if (c.action_increment(i) <= 0.0) continue;
    if (!c.task.observation.load) {
      throw std::invalid_argument("task.action_increment[" + std::to_string(i) +
                                  "] > 0 needs task.observation.load: true (the last torque in s1)");
    }
  }
}

sim::Vector3 ActorScale(const TrainingConfig& c) {
  sim::Vector3 scale = c.action_scale;
  for (int i = 0; i < 3; ++i) {
    if (c.action_increment(i) > 0.0) scale(i) = c.action_increment(i);
  }
  return scale;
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
  auto make_mix = [&](const StageConfig& stage, const std::vector<std::string>& names,
                      std::vector<sim::Trajectory>* mix) {
    for (const std::string& entry : names) {
      for (const std::string& name : sim::ExpandTrajectoryName(entry)) {
        StageConfig one = stage;
        one.trajectory = name;
        mix->push_back(std::move(*make(one)));
      }
    }
  };
  make_mix(config_.stage1, config_.stage1.trajectory_mix, &mix1_);
  make_mix(config_.stage2, config_.stage2.trajectory_mix, &mix2_);
  make_mix(config_.stage1, config_.stage1.check_trajectories, &checks1_);
  make_mix(config_.stage2, config_.stage2.check_trajectories, &checks2_);
  const TrackingTask probe(config_.task, *trajectory1_);
  const sim::Vector3 actor_scale = ActorScale(config_);
  pair1_ = std::make_unique<DdpgAgent>(probe.state1_size(), kPair1.size(), kPair1.Scale(actor_scale),
                                       config_.pair1, rng_, probe.actor1_inputs(), probe.actor1_anchor());
  pair2_ = std::make_unique<DdpgAgent>(probe.state2_size(), kPair2.size(), kPair2.Scale(actor_scale),
                                       config_.pair2, rng_, std::vector<int>{}, probe.actor2_anchor());
  if (config_.mode == TrainerMode::kJoint) {
    EndStage(StageEnding::kSkippedJointMode);  // stage 1; stage 2 is next
  }
}

void Trainer::EndStage(StageEnding why) {
  stage_endings_.push_back(why);
  ++stage_;
  stage_episodes_ = 0;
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

const sim::Trajectory& Trainer::TrainingTrajectory(int stage) {
  const std::vector<sim::Trajectory>& mix = stage == 1 ? mix1_ : mix2_;
  if (mix.empty()) return StageTrajectory(stage);
  const auto n = static_cast<std::int64_t>(mix.size());
  const auto pick = std::min<std::int64_t>(n - 1, static_cast<std::int64_t>(rng_.Uniform() * static_cast<double>(n)));
  return mix[static_cast<std::size_t>(pick)];
}

void Trainer::RestoreProgress(int stage, int episodes, int stage_episodes, std::int64_t total_steps,
                              const std::vector<StageEnding>& stage_endings) {
  stage_ = stage;
  episodes_ = episodes;
  stage_episodes_ = stage_episodes;
  total_steps_ = total_steps;
  stage_endings_ = stage_endings;
}

EpisodeReport Trainer::TrainEpisode() {
  if (finished()) throw std::logic_error("training has finished");
  const int stage = stage_;
  ++episodes_;
  ++stage_episodes_;
  EpisodeReport report = RunEpisode(TrainingTrajectory(stage), stage == 2);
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
      std::vector<const sim::Trajectory*> paths{&StageTrajectory(stage)};
      for (const sim::Trajectory& t : stage == 1 ? checks1_ : checks2_) paths.push_back(&t);
      report.evaluation_rmse = 0.0;
      report.evaluation_steps = 0;
      report.evaluation_terminated = false;
      for (std::size_t i = 0; i < paths.size(); ++i) {
        const sim::Trajectory* path = paths[i];
        // The stage's path keeps the check's id; each further path its own.
        start.episode = EvaluationEpisodeId() + static_cast<std::uint32_t>(i) * kCheckPathIdStride;
        const EpisodeReport check =
            RunEvaluation(env_, model_, config_.task, *path, start, PolicyActor(stage == 2), nullptr, AtLimits::kEnd);
        report.evaluation_rmse = std::max(report.evaluation_rmse, check.position_rmse);
        report.evaluation_steps += check.steps;
        report.evaluation_terminated = report.evaluation_terminated || check.terminated;
      }
      reached = !report.evaluation_terminated && report.evaluation_rmse < sc.threshold;
    }
  }
  if (stage_episodes_ < sc.min_episodes) reached = false;
  if (reached || stage_episodes_ >= sc.max_episodes) {
    EndStage(reached ? StageEnding::kThreshold : StageEnding::kEpisodeLimit);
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
    const Vector a2 = pair2_acts ? pair2_->Act(task.state2(), false, rng_) : Vector(Vector::Zero(kPair2.size()));
    return CommandTorque(config_, JointTorque(a1, a2), task.last_torque());
  };
}

sim::Vector3 CommandTorque(const TrainingConfig& config, const sim::Vector3& actor_output,
                           const sim::Vector3& last_torque) {
  sim::Vector3 torque = ShapedTorque(config, actor_output);
  for (int i = 0; i < 3; ++i) {
    const double step = config.action_increment(i);
    if (step <= 0.0) continue;
    const double bound = config.action_scale(i);
    torque(i) = std::clamp(last_torque(i) + torque(i), -bound, bound);
  }
  return torque;
}

sim::Vector3 ShapedTorque(const TrainingConfig& config, const sim::Vector3& actor_output) {
  sim::Vector3 torque = actor_output;
  const sim::Vector3 scale = ActorScale(config);
  for (int i = 0; i < 3; ++i) {
    const double k = config.action_linear_fraction(i);
    if (k == 1.0) continue;  // linear: the actor's output as it is, bit for bit
    const double s = scale(i);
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
  Vector a2 = Vector::Zero(kPair2.size());
  while (!task.done()) {
    const Vector s1 = task.state1();
    const Vector s2 = task.state2();
    const Vector a1 = pair1_->Act(s1, true, rng_);
    if (pair2_acts) a2 = pair2_->Act(s2, true, rng_);
    env_.Send(CommandTorque(config_, JointTorque(a1, a2), task.last_torque()));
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
    // Each pair answers for its own joints (agent/pair_layout.h): a limit
    // of joint 2 or 3 is pair 1's terminal state, one of joint 1 pair 2's.
    // For the other pair the episode is only cut short (bootstrapped like a
    // time limit); charged for a failure it cannot cause, it learns from noise.
    const bool terminal1 = terminal && kPair1.Owns(violation->joint);
    const bool terminal2 = terminal && kPair2.Owns(violation->joint);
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
