#pragma once

/// @file
/// Sequential training (Algorithm 1 of the paper): stage 1 trains pair 1
/// (joints 2–3) on a planar trajectory with joint 1's torque held at zero
/// until the episode's position RMSE is under its threshold; stage 2 trains
/// both pairs, pair 1 continuing, on a 3D trajectory until RMSE is under its
/// threshold. The joint mode trains both pairs from scratch on the 3D
/// trajectory (the paper's Fig. 5 comparison). Also the deterministic
/// evaluation episode of a trained policy.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "agent/rl/ddpg.h"
#include "agent/rl/rng.h"
#include "agent/task/action_map.h"
#include "agent/task/envelope.h"
#include "agent/task/environment.h"
#include "agent/task/episode.h"
#include "agent/task/pair_layout.h"
#include "agent/task/tracking_task.h"
#include "sim/arm_model.h"
#include "sim/trajectory.h"
#include "sim/twin.h"
#include "util/schema.h"

namespace armtwin::agent {

/// One training stage.
struct StageConfig {
  /// Reference trajectory name (sim/trajectory.h).
  std::string trajectory;
  /// The stage ends when an episode's position RMSE is below this, m.
  double threshold = 0.01;
  /// ...or after this many episodes (with a message saying so).
  int max_episodes = 300;
  /// Points of the trajectory; 0 takes its default (1000 for circle2d, 4000
  /// for helix3d). Shorter episodes are for tests and smoke runs.
  int points = 0;
  /// 0: the threshold judges each training episode, exploration noise and
  /// all (the paper's reading). N > 0: every N-th episode of the stage is
  /// followed by one deterministic episode of the policy alone (no noise, no
  /// learning), and that episode's RMSE is what the threshold judges. Its
  /// env steps are counted apart (EpisodeReport::evaluation_steps).
  int evaluate_every = 0;
  /// With evaluate_every: the check runs on the calm arm, without the
  /// disturbances the training episodes feel (EpisodeStart::undisturbed;
  /// over DDS the reset asks the twin). Training under random loads is
  /// then judged on tracking, the stage's criterion, not on the loads of
  /// one draw. false: the check feels what training feels.
  bool evaluate_undisturbed = false;
  /// The threshold can end the stage only from this stage episode on, and
  /// only checks from it on are candidates for best.ckpt: a policy that
  /// tracks the stage's path after a few episodes has not yet learned what
  /// the stage's disturbances teach. 0: from the first.
  int min_episodes = 0;
  /// The training episodes' references: each episode draws one of these
  /// (uniformly, from the run's generator); `trajectory` is still the path
  /// the stage's checks and threshold judge. Empty: every episode is on
  /// `trajectory`. A policy trained on one path fits that path; one trained
  /// on many tracks a path it has not seen.
  std::vector<std::string> trajectory_mix;
  /// With evaluate_every: more paths each check runs after `trajectory`
  /// (`random:A..B` stands for its paths). The check's figure, the one the
  /// threshold and best.ckpt judge, is the largest RMSE of them all, and a
  /// check ends on a limit if any of its episodes does. A validation set
  /// from outside the training mix (e.g. `random:1001..1002`) picks a policy
  /// that tracks paths it has not seen, not one that fits the stage's path.
  /// Empty: `trajectory` alone.
  std::vector<std::string> check_trajectories;
  /// The twin's command delay (s, sim::TwinConfig::command_delay) for the
  /// stage's episodes, asked for at each reset: one entry for all of them,
  /// several for a draw per training episode (uniform, from the run's
  /// generator); the checks run with the largest. Empty: the twin's own.
  std::vector<double> command_delays;
  /// A curriculum on the delay: over the stage's first `command_delay_ramp`
  /// episodes a training episode draws only among the command_delays up to
  /// the largest × episode / ramp (the smallest at least), so that a policy
  /// that tracks on time meets a period of delay a little at a time. 0: the
  /// whole list from the first episode.
  int command_delay_ramp = 0;
  /// The share of the training episodes that draw a delay > 0 which run
  /// without the scenario's loads (a draw from the run's generator per such
  /// episode; 1: all of them). A period late, an arm under the load
  /// envelope's loads ends its episodes within a few hundred steps, and
  /// those few steps are all a learner sees of being late; calm, it tracks
  /// them whole. 0 (the default): every episode under the loads, and no
  /// draw.
  double late_calm_fraction = 0.0;
  /// The command delays (s) every check runs its paths at, its figure the
  /// worst of them all (at most 4). A stage that trains on time and late
  /// judges both, e.g. [0, 0.01]: a check one period late alone passes
  /// policies that have drifted on time. Empty: the largest of
  /// command_delays (the twin's own when that is empty too).
  std::vector<double> check_command_delays;
  /// Stage 1 only: pair 2 (the yaw) acts and learns in it too, as in stage
  /// 2 (sequential training's stage 1 has it idle). A load about the base
  /// axis spins an idle yaw: with loads on every channel both pairs must
  /// act from the start, and stage 2 is then a second stage of the same
  /// learners (a curriculum: e.g. its command_delays).
  bool both_pairs = false;
  /// The share of the training episodes that hold a scenario drawn from the
  /// run's load envelope (TrainingConfig::envelope), fresh each episode and
  /// from the run's generator, besides the scenario's loads: one or two
  /// loads of any channel and shape, a constant from any step, a knock, a
  /// sine. A calm episode (late_calm_fraction) holds none. The draws are
  /// training's own: the envelope suite's seeds are never drawn. 0 (the
  /// default): none, and no draw.
  double envelope_fraction = 0.0;
  /// The share of the calm episodes (late_calm_fraction) that hold a draw
  /// from the run's late envelope (TrainingConfig::late_envelope) all the
  /// same: calm but for it (EpisodeStart::undisturbed_except), the
  /// scenario's loads still withheld. A period late under the scenario's
  /// loads on every channel an episode ends within a few hundred steps;
  /// under one load it can last, and a late start under a load is met in
  /// training. 0 (the default): none, and no draw.
  double late_envelope_fraction = 0.0;

  /// A stage on `trajectory` with its threshold (m), episode limit and
  /// points (0: the trajectory's default); the other fields at their defaults.
  static StageConfig Of(std::string trajectory, double threshold, int max_episodes, int points = 0) {
    StageConfig s;
    s.trajectory = std::move(trajectory);
    s.threshold = threshold;
    s.max_episodes = max_episodes;
    s.points = points;
    return s;
  }

  /// The keys of a `stage1:`/`stage2:` section and their checks
  /// (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    using util::Range;
    a->Visit("trajectory", &trajectory,
             util::Rule<std::string>{"a trajectory name (required)", [](const std::string& t) { return !t.empty(); }});
    a->Visit("threshold", &threshold, Range::Above(0.0, "m"));
    a->Visit("max_episodes", &max_episodes, Range::AtLeast(1.0));
    a->Visit("min_episodes", &min_episodes, Range::AtLeast(0.0));
    a->Visit("trajectory_mix", &trajectory_mix);
    a->Visit("check_trajectories", &check_trajectories);
    a->Visit("points", &points,
             Range::Closed(0.0, sim::kMaxTrajectoryPoints).Says("in [0, 1000000] (0: the default)"));
    a->Visit("evaluate_every", &evaluate_every, Range::AtLeast(0.0).Says(">= 0 (0: judge training episodes)"));
    a->Visit("evaluate_undisturbed", &evaluate_undisturbed);
    a->Visit("command_delays", &command_delays);
    a->Visit("command_delay_ramp", &command_delay_ramp, Range::AtLeast(0.0).Says(">= 0 episodes (0: none)"));
    a->Visit("late_calm_fraction", &late_calm_fraction, Range::Closed(0.0, 1.0));
    a->Visit("check_command_delays", &check_command_delays);
    a->Visit("both_pairs", &both_pairs);
    a->Visit("envelope_fraction", &envelope_fraction, Range::Closed(0.0, 1.0));
    a->Visit("late_envelope_fraction", &late_envelope_fraction, Range::Closed(0.0, 1.0));
  }
};

/// How the pairs are trained: sequential (Algorithm 1) or joint (both pairs
/// from scratch on stage 2's trajectory).
enum class TrainerMode { kSequential, kJoint };
/// Their words in configs: "sequential", "joint".
constexpr std::array<util::EnumName<TrainerMode>, 2> Names(TrainerMode) {
  return {{{TrainerMode::kSequential, "sequential"}, {TrainerMode::kJoint, "joint"}}};
}

/// Why a stage ended.
enum class StageEnding { kThreshold, kEpisodeLimit, kSkippedJointMode };
/// Their words in logs and checkpoints: "threshold", "episode limit",
/// "skipped (joint mode)".
constexpr std::array<util::EnumName<StageEnding>, 3> Names(StageEnding) {
  return {{{StageEnding::kThreshold, "threshold"},
           {StageEnding::kEpisodeLimit, "episode limit"},
           {StageEnding::kSkippedJointMode, "skipped (joint mode)"}}};
}

/// Everything a training run is made of; loaded from YAML
/// (agent/train/training_config.h).
struct TrainingConfig {
  /// Seed of the run's one generator.
  sim::Seed seed = 1;
  /// sequential (Algorithm 1) or joint (both pairs from scratch on stage 2's
  /// trajectory).
  TrainerMode mode = TrainerMode::kSequential;
  /// Observations and rewards.
  TaskConfig task;
  /// How the actors' outputs become torques, and the tracking error that
  /// ends a training episode (agent/task/action_map.h); kept in `task:`.
  ActionConfig action;
  /// Pair 1 (joints 2–3) and pair 2 (joint 1).
  DdpgConfig pair1, pair2;
  StageConfig stage1 = StageConfig::Of("circle2d", 0.01, 300);
  StageConfig stage2 = StageConfig::Of("helix3d", 0.001, 600);
  /// Checkpoint every this many episodes (and at the end).
  int checkpoint_every = 5;
  /// The load envelope the stages' envelope_fraction draws from
  /// (agent/task/envelope.h; the defaults are scenarios/envelope.yaml's).
  EnvelopeConfig envelope;
  /// The one late_envelope_fraction draws from (the same defaults).
  EnvelopeConfig late_envelope;

  /// The keys of a training config and their checks (util/schema.h;
  /// the layout is agent/train/training_config.h's). The `task:` section holds
  /// ActionConfig's fields beside TaskConfig's sections.
  template <typename Archive>
  void Serialize(Archive* a) {
    using util::Range;
    a->Visit("seed", &seed);
    a->Visit("mode", &mode);
    a->Visit("checkpoint_every", &checkpoint_every, Range::AtLeast(1.0));
    a->Group("task", [this](auto* t) {
      action.Serialize(t);
      task.Serialize(t);
    });
    a->Section("pair1", &pair1);
    a->Section("pair2", &pair2);
    a->Section("stage1", &stage1);
    a->Section("stage2", &stage2);
    a->Section("envelope", &envelope);
    a->Section("late_envelope", &late_envelope);
    // The twin's sections, read by sim/.
    a->Allow("arm");
    a->Allow("twin");
  }
};

/// Throws std::invalid_argument naming the key for an invalid config.
void Validate(const TrainingConfig& config);

/// One twin of a vectorised training: its environment, and the model
/// options its episodes ask for (a twin that has drifted its own way; none:
/// the twin as it is configured).
struct FleetTwin {
  Environment* env = nullptr;
  std::optional<sim::ModelOptions> model_options;
};

/// Where the learner's time went, summed over the training steps of a
/// run (checks aside), s. Over DDS `receive` is the wait for the twins'
/// states that the updates did not hide; in-process `send` is the
/// integration itself.
struct TrainerTimes {
  /// The actors' forward passes (with exploration) and the commands' make.
  double act = 0.0;
  /// Environment::Send of every twin of the lockstep step.
  double send = 0.0;
  /// The gradient updates.
  double update = 0.0;
  /// Environment::Receive of every twin.
  double receive = 0.0;
  /// Rewards, limits, and storing the transitions.
  double observe = 0.0;
  /// Lockstep steps, and the env steps they made (≤ twins × steps: a twin
  /// whose episode has ended waits for the round's others).
  std::int64_t lockstep_steps = 0;
  std::int64_t env_steps = 0;
};

class Trainer {
 public:
  /// @param model the arm (for the reference trajectories' inverse
  ///   kinematics and the joint limits; never inside a policy).
  Trainer(const TrainingConfig& config, const sim::ArmModel& model, Environment& env);
  /// A vectorised training over the twins of `fleet` (at least one) in lockstep: each
  /// round starts one training episode on each twin (episodes numbered in
  /// the twins' order), sends every twin its command, runs the updates
  /// due for the env steps made (DdpgConfig::updates_per_step each), then
  /// takes every twin's state; a twin whose episode ended waits for the
  /// round's others. All transitions go to the same replay buffers. The
  /// stage's checks run on the first twin, after the round. One twin is
  /// exactly the one-environment trainer, bit for bit.
  Trainer(const TrainingConfig& config, const sim::ArmModel& model, std::vector<FleetTwin> fleet);

  /// Trains one episode of the current stage and advances the stage when
  /// its threshold or episode limit is reached. One twin only.
  EpisodeReport TrainEpisode();
  /// One round: an episode on each twin at once (fewer when the stage's
  /// episode limit is nearer), then the stage's check when one falls due
  /// in the round (its figures in the report of the last episode it was
  /// due at), and the stage's end when its threshold or limit is reached.
  /// The reports are in the twins' order.
  std::vector<EpisodeReport> TrainRound();
  /// Twins in lockstep.
  int twins() const { return static_cast<int>(twins_.size()); }
  const TrainerTimes& times() const { return times_; }

  /// True when the last stage has ended.
  bool finished() const { return stage_ > 2; }
  /// Current stage: 1, 2, or 3 once finished.
  int stage() const { return stage_; }
  /// Why each ended stage ended, in order (util::NameOf gives the words).
  const std::vector<StageEnding>& stage_endings() const { return stage_endings_; }

  /// One deterministic episode (no exploration, no learning) on `trajectory`,
  /// with both pairs acting. `trace` receives every step when given.
  /// `start` gives the flag and model options (its id and initial state are
  /// the trainer's: EvaluationEpisodeId() and the trajectory's first point).
  EpisodeReport Evaluate(const sim::Trajectory& trajectory,
                         const std::function<void(const TraceRow&)>& trace = nullptr,
                         EpisodeStart start = {});

  /// Both pairs' deterministic actions (pair 2's zero unless pair2_acts),
  /// for RunEvaluation.
  Actor PolicyActor(bool pair2_acts);
  /// Reset id of deterministic episodes: apart from the training ones
  /// (sim::kEvaluationEpisodeBase + episodes so far).
  std::uint32_t EvaluationEpisodeId() const;

  DdpgAgent& pair1() { return *pair1_; }
  DdpgAgent& pair2() { return *pair2_; }
  Rng& rng() { return rng_; }
  const TrainingConfig& config() const { return config_; }
  int episodes() const { return episodes_; }
  int stage_episodes() const { return stage_episodes_; }
  std::int64_t total_steps() const { return total_steps_; }
  /// Restores the counters (checkpoint resume).
  void RestoreProgress(int stage, int episodes, int stage_episodes, std::int64_t total_steps,
                       const std::vector<StageEnding>& stage_endings);

  /// The path stage `stage` (1 or 2) is judged on: its checks and threshold.
  const sim::Trajectory& StageTrajectory(int stage) const;
  /// The reference of the stage's next training episode (a draw from its
  /// trajectory_mix, or StageTrajectory()).
  const sim::Trajectory& TrainingTrajectory(int stage);
  /// The command delay of a training episode of a stage with config `sc`
  /// (a draw from command_delays when it has several; nothing: the twin's).
  std::optional<double> TrainingDelay(const StageConfig& sc);

 private:
  // One training episode on each of the first paths.size() twins, in
  // lockstep (exploring, learning); pair 2 acts in stage 2. Ids from
  // first_id on, each with its command delay (nothing: the twin's) and
  // whether it runs without the scenario's loads (`calm`; empty: none does),
  // and the loads it holds besides them (`loads`: held before its reset,
  // released at its end; empty: none).
  std::vector<EpisodeReport> RunEpisodes(const std::vector<const sim::Trajectory*>& paths, bool pair2_acts,
                                         std::uint32_t first_id, const std::vector<std::optional<double>>& delays,
                                         const std::vector<bool>& calm = {},
                                         const std::vector<EnvelopeScenario>& loads = {});
  // A training episode's draw from `envelope` for a path of `points`
  // points with probability `fraction`, or none.
  std::optional<EnvelopeScenario> TrainingLoads(const EnvelopeConfig& envelope, double fraction, std::size_t points);
  // The stage's check of the policy alone, into `report`.
  void RunCheck(int stage, EpisodeReport* report);
  // Records why the current stage ended.
  void EndStage(StageEnding why);

  TrainingConfig config_;
  sim::ArmModel model_;
  std::vector<FleetTwin> twins_;
  Environment& env_;  // the first twin's: checks and Evaluate
  Rng rng_;
  std::unique_ptr<DdpgAgent> pair1_, pair2_;
  std::unique_ptr<sim::Trajectory> trajectory1_, trajectory2_;
  /// Each stage's trajectory_mix, made once.
  std::vector<sim::Trajectory> mix1_, mix2_;
  /// Each stage's check_trajectories, made once.
  std::vector<sim::Trajectory> checks1_, checks2_;
  int stage_ = 1;
  int episodes_ = 0;
  int stage_episodes_ = 0;
  std::int64_t total_steps_ = 0;
  std::vector<StageEnding> stage_endings_;
  TrainerTimes times_;
};

}  // namespace armtwin::agent
