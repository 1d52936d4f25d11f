#include "agent/train/trainer.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "util/format.h"

namespace armtwin::agent {
namespace {

using Clock = std::chrono::steady_clock;

// Episode ids of a check's further paths: the check's id plus i times this.
constexpr std::uint32_t kCheckPathIdStride = 10000000;
// At most this many check_trajectories, and check_command_delays (their ids
// stay within uint32).
constexpr std::size_t kMaxCheckPaths = 100;
constexpr std::size_t kMaxCheckDelays = 4;

}  // namespace

void Validate(const TrainingConfig& c) {
  util::ValidateFields(c, "");
  if (c.action.increment(0) > 0.0 && !(c.task.observation.load && c.task.observation.load_pair2)) {
    throw std::invalid_argument(
        "task.action_increment[0] > 0 needs task.observation.load and load_pair2: true (joint 1's last torque in "
        "s2)");
  }
  if (c.task.observation.load_pair2 && !c.task.observation.load) {
    throw std::invalid_argument("task.observation.load_pair2: true needs task.observation.load: true");
  }
  if (c.task.observation.pending_command && !c.task.observation.load) {
    throw std::invalid_argument("task.observation.pending_command: true needs task.observation.load: true");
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
  for (const StageConfig* stage : {&c.stage1, &c.stage2}) {
    const std::string name = "stage" + std::string(stage == &c.stage1 ? "1" : "2");
    for (double delay : stage->command_delays) {
      util::Require(std::isfinite(delay) && delay >= 0.0, name + ".command_delays", ">= 0 s each", delay);
    }
    for (double delay : stage->check_command_delays) {
      util::Require(std::isfinite(delay) && delay >= 0.0, name + ".check_command_delays", ">= 0 s each", delay);
    }
    if (stage->check_command_delays.size() > kMaxCheckDelays) {
      throw std::invalid_argument(name + ".check_command_delays: at most " + std::to_string(kMaxCheckDelays) +
                                  " delays, got " + std::to_string(stage->check_command_delays.size()));
    }
  }
  for (int i = 0; i < 3; ++i) {
    if (c.action.increment_late(i) <= 0.0) continue;
    if (c.action.increment(i) <= 0.0) {
      throw std::invalid_argument("task.action_increment_late[" + std::to_string(i) +
                                  "] > 0 needs task.action_increment[" + std::to_string(i) +
                                  "] > 0 (it scales that joint's increment)");
    }
    if (!c.task.observation.command_lateness) {
      throw std::invalid_argument("task.action_increment_late[" + std::to_string(i) +
                                  "] > 0 needs task.observation.command_lateness: true (the lateness it follows)");
    }
  }
  for (int i = 0; i < 3; ++i) {
    if (c.action.increment_momentum(i) > 0.0 && c.action.increment(i) <= 0.0) {
      throw std::invalid_argument("task.action_increment_momentum[" + std::to_string(i) +
                                  "] > 0 needs task.action_increment[" + std::to_string(i) +
                                  "] > 0 (it carries on that joint's increment)");
    }
  }
  for (int i = 1; i < 3; ++i) {
    if (c.action.increment(i) <= 0.0) continue;
    if (!c.task.observation.load) {
      throw std::invalid_argument("task.action_increment[" + std::to_string(i) +
                                  "] > 0 needs task.observation.load: true (the last torque in s1)");
    }
  }
}

namespace {

// The torque `task` commands for the actors' outputs (joint order): the
// increments, bases and fixed feedback of the config (ActionTorque).
sim::Vector3 TaskTorque(const ActionConfig& config, const sim::Vector3& output, const TrackingTask& task) {
  return ActionTorque(config, output, task.last_torque(), task.last_command(),
                      Feedback(config, task.commanded_joint_error(), task.commanded_rate_error()),
                      Feedback(config, task.joint_error(), task.rate_error()), task.lateness(),
                      task.command_before_last(),
                      Feedback(config, task.commanded_joint_error_before(), task.commanded_rate_error_before()));
}

std::vector<FleetTwin> CheckedTwins(std::vector<FleetTwin> twins) {
  if (twins.empty()) throw std::invalid_argument("a training needs at least one twin");
  for (std::size_t k = 0; k < twins.size(); ++k) {
    if (twins[k].env == nullptr) throw std::invalid_argument("twin " + std::to_string(k) + " has no environment");
  }
  return twins;
}

}  // namespace

Trainer::Trainer(const TrainingConfig& config, const sim::ArmModel& model, Environment& env)
    : Trainer(config, model, std::vector<FleetTwin>{FleetTwin{&env, std::nullopt}}) {}

Trainer::Trainer(const TrainingConfig& config, const sim::ArmModel& model, std::vector<FleetTwin> fleet)
    : config_(config),
      model_(model),
      twins_(CheckedTwins(std::move(fleet))),
      env_(*twins_.front().env),
      rng_(config.seed) {
  Validate(config_);
  for (const FleetTwin& twin : twins_) {
    if (twin.env->control_period() != env_.control_period()) {
      throw std::invalid_argument("the twins of a training must share one control period: " + env_.Describe() +
                                  " has " + util::FormatDouble(env_.control_period()) + " s, " +
                                  twin.env->Describe() + " " + util::FormatDouble(twin.env->control_period()) +
                                  " s");
    }
  }
  for (int i = 0; i < 3; ++i) {
    if (config_.action.scale(i) > model_.torque_limit(i)) {
      throw std::invalid_argument("task.action_scale[" + std::to_string(i) + "] = " +
                                  std::to_string(config_.action.scale(i)) + " exceeds the arm's torque limit " +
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
  const sim::Vector3 actor_scale = ActorScale(config_.action);
  pair1_ = std::make_unique<DdpgAgent>(probe.state1_size(), kPair1.size(), kPair1.Scale(actor_scale),
                                       config_.pair1, rng_, probe.actor1_inputs(), probe.actor1_anchor());
  pair2_ = std::make_unique<DdpgAgent>(probe.state2_size(), kPair2.size(), kPair2.Scale(actor_scale),
                                       config_.pair2, rng_, probe.actor2_inputs(), probe.actor2_anchor());
  if (twins_.size() > 1) {
    pair1_->SetStreams(twins());
    pair2_->SetStreams(twins());
  }
  if (config_.mode == TrainerMode::kJoint) {
    EndStage(StageEnding::kSkippedJointMode);  // stage 1; stage 2 is next
  }
}

void Trainer::EndStage(StageEnding why) {
  stage_endings_.push_back(why);
  ++stage_;
  stage_episodes_ = 0;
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

std::optional<double> Trainer::TrainingDelay(const StageConfig& sc) {
  if (sc.command_delays.empty()) return std::nullopt;
  if (sc.command_delays.size() == 1) return sc.command_delays.front();
  std::vector<double> delays = sc.command_delays;
  if (sc.command_delay_ramp > 0 && stage_episodes_ < sc.command_delay_ramp) {
    const double largest = *std::max_element(delays.begin(), delays.end());
    const double reach = largest * static_cast<double>(stage_episodes_) / sc.command_delay_ramp;
    const double smallest = *std::min_element(delays.begin(), delays.end());
    delays.erase(std::remove_if(delays.begin(), delays.end(),
                                [&](double d) { return d > std::max(reach, smallest); }),
                 delays.end());
  }
  const auto n = static_cast<std::int64_t>(delays.size());
  const auto pick = std::min<std::int64_t>(n - 1, static_cast<std::int64_t>(rng_.Uniform() * static_cast<double>(n)));
  return delays[static_cast<std::size_t>(pick)];
}

std::optional<EnvelopeScenario> Trainer::TrainingLoads(const EnvelopeConfig& envelope, double fraction,
                                                      std::size_t points) {
  if (fraction <= 0.0 || rng_.Uniform() >= fraction) return std::nullopt;
  // Its own seed from the run's generator: a draw is a function of (seed,
  // index) alone, and the suite's seeds are a handful of small numbers.
  const std::uint64_t seed = rng_.Next();
  std::vector<EnvelopeScenario> draw = DrawEnvelope(envelope, seed, 1, static_cast<std::int64_t>(points) - 1,
                                                    env_.control_period());
  for (EnvelopeLoad& load : draw.front().loads) load.request.id = "training_" + load.request.id;
  return std::move(draw.front());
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
  if (twins_.size() != 1) {
    throw std::logic_error("TrainEpisode is for one twin; a training over " + std::to_string(twins_.size()) +
                           " runs TrainRound");
  }
  return TrainRound().front();
}

std::vector<EpisodeReport> Trainer::TrainRound() {
  if (finished()) throw std::logic_error("training has finished");
  const int stage = stage_;
  const StageConfig& sc = stage == 1 ? config_.stage1 : config_.stage2;
  // A round never runs the stage past its episode limit.
  const int count = std::clamp(sc.max_episodes - stage_episodes_, 1, twins());
  std::vector<const sim::Trajectory*> paths;
  for (int k = 0; k < count; ++k) paths.push_back(&TrainingTrajectory(stage));
  std::vector<std::optional<double>> delays;
  for (int k = 0; k < count; ++k) delays.push_back(TrainingDelay(sc));
  std::vector<bool> calm(delays.size(), false);
  if (sc.late_calm_fraction > 0.0) {
    for (std::size_t k = 0; k < delays.size(); ++k) {
      if (delays[k].value_or(0.0) > 0.0) calm[k] = sc.late_calm_fraction >= 1.0 || rng_.Uniform() < sc.late_calm_fraction;
    }
  }
  std::vector<EnvelopeScenario> loads(paths.size());
  if (sc.envelope_fraction > 0.0 || sc.late_envelope_fraction > 0.0) {
    for (std::size_t k = 0; k < paths.size(); ++k) {
      const bool quiet = k < calm.size() && calm[k];
      std::optional<EnvelopeScenario> draw =
          quiet ? TrainingLoads(config_.late_envelope, sc.late_envelope_fraction, paths[k]->size())
                : TrainingLoads(config_.envelope, sc.envelope_fraction, paths[k]->size());
      if (draw) loads[k] = std::move(*draw);
    }
  }
  std::vector<EpisodeReport> reports =
      RunEpisodes(paths, stage == 2 || sc.both_pairs, static_cast<std::uint32_t>(episodes_ + 1), delays, calm, loads);
  bool reached = false;
  int check_at = -1;
  for (std::size_t k = 0; k < reports.size(); ++k) {
    EpisodeReport& r = reports[k];
    r.stage = stage;
    r.twin = static_cast<int>(k);
    r.episode = ++episodes_;
    r.stage_episode = ++stage_episodes_;
    if (sc.evaluate_every > 0) {
      if (r.stage_episode % sc.evaluate_every == 0) check_at = static_cast<int>(k);
    } else if (!r.terminated && r.position_rmse < sc.threshold) {
      reached = true;
    }
  }
  if (check_at >= 0) {
    EpisodeReport& r = reports[static_cast<std::size_t>(check_at)];
    RunCheck(stage, &r);
    reached = !r.evaluation_terminated && r.evaluation_rmse < sc.threshold;
  }
  if (stage_episodes_ < sc.min_episodes) reached = false;
  if (reached || stage_episodes_ >= sc.max_episodes) {
    EndStage(reached ? StageEnding::kThreshold : StageEnding::kEpisodeLimit);
  }
  return reports;
}

void Trainer::RunCheck(int stage, EpisodeReport* report) {
  const StageConfig& sc = stage == 1 ? config_.stage1 : config_.stage2;
  EpisodeStart start;
  start.undisturbed = sc.evaluate_undisturbed;
  start.model_options = twins_.front().model_options;
  std::vector<std::optional<double>> delays(sc.check_command_delays.begin(), sc.check_command_delays.end());
  if (delays.empty()) {
    delays.push_back(sc.command_delays.empty() ? std::nullopt
                                               : std::optional<double>(*std::max_element(
                                                     sc.command_delays.begin(), sc.command_delays.end())));
  }
  std::vector<const sim::Trajectory*> paths{&StageTrajectory(stage)};
  for (const sim::Trajectory& t : stage == 1 ? checks1_ : checks2_) paths.push_back(&t);
  report->evaluation_rmse = 0.0;
  report->evaluation_steps = 0;
  report->evaluation_terminated = false;
  for (std::size_t i = 0; i < paths.size() * delays.size(); ++i) {
    start.command_delay = delays[i / paths.size()];
    // The stage's path at the first delay keeps the check's id; each further
    // run its own.
    start.episode = EvaluationEpisodeId() + static_cast<std::uint32_t>(i) * kCheckPathIdStride;
    const EpisodeReport check = RunEvaluation(env_, model_, config_.task, *paths[i % paths.size()], start,
                                              PolicyActor(stage == 2 || sc.both_pairs), nullptr, AtLimits::kEnd);
    report->evaluation_rmse = std::max(report->evaluation_rmse, check.position_rmse);
    report->evaluation_steps += check.steps;
    report->evaluation_terminated = report->evaluation_terminated || check.terminated;
  }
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
    return TaskTorque(config_.action, JointTorque(a1, a2), task);
  };
}

std::vector<EpisodeReport> Trainer::RunEpisodes(const std::vector<const sim::Trajectory*>& paths, bool pair2_acts,
                                                std::uint32_t first_id,
                                                const std::vector<std::optional<double>>& delays,
                                                const std::vector<bool>& calm,
                                                const std::vector<EnvelopeScenario>& loads) {
  const auto start_time = Clock::now();
  const std::size_t n = paths.size();
  std::vector<std::vector<sim::NamedDisturbance>> held(n);
  for (std::size_t k = 0; k < n && k < loads.size(); ++k) {
    for (const EnvelopeLoad& load : loads[k].loads) held[k].push_back(sim::NamedDisturbance{
        load.request.id, sim::ToProfile(load.request, 0, twins_[k].env->control_period(), model_.max_disturbance)});
    if (!held[k].empty()) twins_[k].env->HoldDisturbances(held[k]);
  }
  std::vector<std::unique_ptr<TrackingTask>> tasks;
  std::vector<EpisodeReport> reports(n);
  for (std::size_t k = 0; k < n; ++k) {
    tasks.push_back(std::make_unique<TrackingTask>(config_.task, *paths[k]));
    EpisodeStart start;
    start.episode = first_id + static_cast<std::uint32_t>(k);
    start.model_options = twins_[k].model_options;
    if (k < delays.size()) start.command_delay = delays[k];
    start.undisturbed = k < calm.size() && calm[k];
    // A calm episode with loads of its own is calm but for them.
    if (start.undisturbed) {
      for (const sim::NamedDisturbance& d : held[k]) start.undisturbed_except.push_back(d.id);
    }
    if (k < loads.size()) reports[k].loads = loads[k].Describe();
    twins_[k].env->AnnouncePath(start.episode, *paths[k]);
    tasks[k]->Begin(twins_[k].env->Reset(StartOf(*paths[k], start)));
    pair1_->BeginEpisode(static_cast<int>(k));
    pair2_->BeginEpisode(static_cast<int>(k));
  }
  const Rewards worst = WorstRewards(config_.task.reward, model_.link_length(1) + model_.link_length(2));
  std::vector<Vector> s1(n), s2(n), a1(n), a2(n, Vector::Zero(kPair2.size()));
  std::vector<bool> running(n);
  std::size_t live = 0;
  for (std::size_t k = 0; k < n; ++k) {
    running[k] = !tasks[k]->done();
    if (running[k]) {
      ++live;
    } else {
      Summarise(*tasks[k], start_time, &reports[k]);
    }
  }
  std::int64_t steps = total_steps_;  // env steps of the run before this lockstep step
  auto lap = Clock::now();
  const auto charge = [&lap](double* account) {
    const auto now = Clock::now();
    *account += std::chrono::duration<double>(now - lap).count();
    lap = now;
  };
  while (live > 0) {
    for (std::size_t k = 0; k < n; ++k) {
      if (!running[k]) continue;
      const int stream = static_cast<int>(k);
      s1[k] = tasks[k]->state1();
      s2[k] = tasks[k]->state2();
      a1[k] = pair1_->Act(s1[k], true, rng_, stream);
      if (pair2_acts) a2[k] = pair2_->Act(s2[k], true, rng_, stream);
      const sim::Vector3 torque =
          TaskTorque(config_.action, JointTorque(a1[k], a2[k]), *tasks[k]);
      charge(&times_.act);
      // Each twin starts on its period as soon as it has its command.
      twins_[k].env->Send(torque);
      tasks[k]->RecordCommand(torque);
      charge(&times_.send);
    }
    // The updates need only the replay buffer, not the new states: they run
    // while the twins integrate the period (and, over DDS, while the states
    // travel back), so the round trip hides behind them. Each update thus
    // samples the transitions up to the previous step. The count is the
    // updates due for the env steps this lockstep step makes.
    const auto made = static_cast<std::int64_t>(live);
    pair1_->Train(rng_, UpdatesDue(config_.pair1.updates_per_step, steps, steps + made));
    if (pair2_acts) pair2_->Train(rng_, UpdatesDue(config_.pair2.updates_per_step, steps, steps + made));
    steps += made;
    ++times_.lockstep_steps;
    times_.env_steps += made;
    charge(&times_.update);
    for (std::size_t k = 0; k < n; ++k) {
      if (!running[k]) continue;
      const int stream = static_cast<int>(k);
      TrackingTask& task = *tasks[k];
      EpisodeReport& report = reports[k];
      const sim::TwinState state = twins_[k].env->Receive();
      charge(&times_.receive);
      const Rewards r = task.Advance(state);
      std::optional<sim::LimitViolation> violation = sim::FindJointLimitViolation(model_, state);
      if (!violation) violation = TrackingFailure(config_.action, task.joint_error());
      const bool terminal = violation.has_value();
      // Each pair answers for its own joints (agent/task/pair_layout.h): a limit
      // of joint 2 or 3 is pair 1's terminal state, one of joint 1 pair 2's.
      // For the other pair the episode is only cut short (bootstrapped like
      // a time limit); charged for a failure it cannot cause, it learns from
      // noise.
      const bool terminal1 = terminal && kPair1.Owns(violation->joint);
      const bool terminal2 = terminal && kPair2.Owns(violation->joint);
      const bool end = terminal || task.done();
      // The terminal transition is charged TerminalPenalty. (r2's position
      // term is unclipped, so its r_min includes the largest tip error the
      // arm's reach allows; without it, pair 2 learns to end bad episodes
      // early by spinning the base onto its limit.)
      const double penalty1 = terminal1 ? TerminalPenalty(worst.r1, config_.pair1.gamma) : 0.0;
      const double penalty2 = terminal2 ? TerminalPenalty(worst.r2, config_.pair2.gamma) : 0.0;
      pair1_->Observe(s1[k], a1[k], config_.pair1.reward_scale * (r.r1 + penalty1), task.state1(), terminal1, end,
                      stream);
      if (pair2_acts) {
        pair2_->Observe(s2[k], a2[k], config_.pair2.reward_scale * (r.r2 + penalty2), task.state2(), terminal2, end,
                        stream);
      }
      ++report.steps;
      if (terminal) {
        report.terminated = true;
        report.termination = "step " + std::to_string(state.step) + ": " + violation->message;
      }
      if (end) {
        running[k] = false;
        --live;
        Summarise(task, start_time, &report);
      }
      charge(&times_.observe);
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!held[k].empty()) twins_[k].env->ReleaseDisturbances(held[k]);
  }
  for (EpisodeReport& report : reports) {
    total_steps_ += report.steps;
    report.total_steps = total_steps_;
  }
  return reports;
}

}  // namespace armtwin::agent
