#include "agent/train/training_run.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "agent/train/checkpoint.h"
#include "agent/train/run_directory.h"
#include "agent/train/run_files.h"
#include "agent/train/trainer.h"
#include "agent/train/training_config.h"
#include "sim/csv.h"
#include "sim/scenario.h"
#include "util/file.h"
#include "util/format.h"
#include "util/schema_json.h"
#include "util/schema_yaml.h"

namespace armtwin::agent {
namespace {

using Clock = std::chrono::steady_clock;

// The stage whose best check is kept as best.ckpt.
constexpr int kLastStage = 2;

std::string Duration(double seconds) {
  char text[32];
  const int s = static_cast<int>(seconds);
  std::snprintf(text, sizeof(text), "%dm%02ds", s / 60, s % 60);
  return text;
}

std::string Millimetres(double metres) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3f mm", metres * 1e3);
  return text;
}

void Say(const std::function<void(const std::string&)>& hook, const std::string& text) {
  if (hook) hook(text);
}

// What a round of episodes changes in the learner, kept while the round
// runs so that it can be undone: the networks, optimisers, generator and
// progress (SaveTrainerState) and the replay buffers (ReplayBuffer::Mark).
// Undone, the round runs again exactly as it first would have.
class RoundMark {
 public:
  explicit RoundMark(Trainer& trainer) : trainer_(trainer), state_(SaveTrainerState(trainer)) {
    trainer_.pair1().buffer().Mark();
    trainer_.pair2().buffer().Mark();
  }
  ~RoundMark() {
    trainer_.pair1().buffer().ClearMark();
    trainer_.pair2().buffer().ClearMark();
  }
  RoundMark(const RoundMark&) = delete;
  RoundMark& operator=(const RoundMark&) = delete;

  void RollBack() {
    RestoreTrainerState(state_, trainer_);
    trainer_.pair1().buffer().RollBack();
    trainer_.pair2().buffer().RollBack();
  }

 private:
  Trainer& trainer_;
  std::string state_;
};

// timing.json: where this process's training time went (TrainerTimes).
void SaveTiming(const std::string& path, Trainer& trainer, std::size_t twins, double wall_seconds) {
  TimingRecord timing;
  timing.twins = twins;
  timing.wall_seconds = wall_seconds;
  timing.times = trainer.times();
  timing.pair1_updates = trainer.pair1().updates();
  timing.pair2_updates = trainer.pair2().updates();
  util::AtomicFile out(path);
  out.stream() << util::ToJsonObject(timing).dump(2) << "\n";
  out.Commit();
}

}  // namespace

std::string ProgressLine(const EpisodeReport& r, const TrainingProgress& p) {
  const std::string evaluation = r.evaluation_rmse >= 0.0 ? ", policy alone " + Millimetres(r.evaluation_rmse) : "";
  const std::string ending = r.terminated ? " (ended at " + r.termination + ")" : "";
  char line[512];
  std::snprintf(line, sizeof(line),
                "stage %d episode %d (%d in stage): RMSE %.3f mm%s, return %.1f, %.0f env steps/s, elapsed %s, "
                "at most %s left",
                r.stage, r.episode, r.stage_episode, r.position_rmse * 1e3, evaluation.c_str(),
                r.stage == 1 ? r.return1 : r.return1 + r.return2, p.steps_per_second,
                Duration(p.elapsed_seconds).c_str(), Duration(p.remaining_seconds).c_str());
  return line + ending;
}

namespace {

// What a training runs: its config as the run keeps it, and its twins with
// the disturbances each holds.
struct TrainingPlan {
  std::string config_text;
  // On resume: --set changed the checkpoint's config.
  bool reconfigured = false;
  TrainingConfig config;
  sim::ArmModel model;
  std::vector<Environment*> envs;
  std::vector<std::vector<sim::NamedDisturbance>> held;
  std::vector<FleetTwin> fleet;
};

// Reads the config (on resume the run's own: it is what the networks were
// made from), starts or adopts the run directory, and gives every twin its
// disturbances: --scenario (kept in the run, which a resumed run reads
// again), a fleet member's own, and whatever else it holds
// (--wait-disturbances).
TrainingPlan PlanTraining(const TrainingRunSpec& spec, RunDirectory& run, EnvironmentProvider& environments,
                          const TrainingHooks& hooks) {
  TrainingPlan plan;
  plan.config_text = spec.resume ? ReadCheckpointConfig(run.checkpoint()) : util::ReadTextFile(spec.config_path);
  // The run's config.yaml and checkpoints carry the seed it ran with.
  if (spec.seed) plan.config_text = WithSeed(plan.config_text, *spec.seed);
  const std::string given = plan.config_text;
  for (const std::string& assignment : spec.set) {
    if (spec.resume && assignment.rfind("stage1.", 0) != 0 && assignment.rfind("stage2.", 0) != 0) {
      throw std::invalid_argument("--set '" + assignment +
                                  "' on --resume: only stage1.* and stage2.* keys can change on a resume (the "
                                  "curriculum from the checkpoint on); the rest made the networks and the run so far");
    }
    plan.config_text = WithValue(plan.config_text, assignment);
  }
  plan.reconfigured = spec.resume && plan.config_text != given;
  if (spec.command_delay) {
    const std::string delays = "=[" + util::FormatDouble(*spec.command_delay) + "]";
    for (const char* stage : {"stage1", "stage2"}) {
      plan.config_text = WithValue(plan.config_text, std::string(stage) + ".command_delays" + delays);
    }
  }
  plan.config = ParseTrainingConfig(plan.config_text);
  plan.model = sim::ParseArmModel(plan.config_text);
  const sim::TwinConfig twin_config = sim::ParseTwinConfig(plan.config_text);
  if (!spec.resume) run.StartFresh(plan.config_text, !spec.scenario.empty());
  const std::string scenario_path = run.AdoptScenario(spec.scenario, spec.resume);
  std::vector<sim::NamedDisturbance> disturbances;
  if (!scenario_path.empty()) disturbances = sim::LoadScenario(scenario_path, plan.model.max_disturbance);
  plan.envs = environments.GetFleet(plan.model, twin_config);
  // The fleet's own settings: given, or on resume the run's.
  std::vector<FleetMember> members = spec.fleet;
  if (members.empty() && spec.resume && std::filesystem::exists(run.File("fleet.yaml"))) {
    members = LoadFleet(run.File("fleet.yaml"));
  }
  if (!members.empty() && members.size() != plan.envs.size()) {
    throw std::invalid_argument("the fleet names " + std::to_string(members.size()) + " twins, the run has " +
                                std::to_string(plan.envs.size()));
  }
  if (members.empty()) members.resize(plan.envs.size());
  if (plan.envs.size() > 1 || HasOwnSettings(members)) members = KeepFleet(run.dir(), members);
  plan.held.resize(plan.envs.size());
  for (std::size_t k = 0; k < plan.envs.size(); ++k) {
    Environment& env = *plan.envs[k];
    plan.held[k] = members[k].scenario.empty() ? disturbances
                                               : sim::LoadScenario(members[k].scenario, plan.model.max_disturbance);
    env.HoldDisturbances(plan.held[k]);
    if (spec.wait_disturbances > 0) {
      env.AwaitHeldDisturbances(static_cast<std::size_t>(spec.wait_disturbances), true, "--wait-disturbances");
    }
    Say(hooks.info, "the " + env.Describe() + " holds " + std::to_string(env.held_disturbances()) +
                        " disturbance(s)");
    plan.fleet.push_back({&env, members[k].ModelOptionsFor(plan.model)});
  }
  return plan;
}

// The learner and the run directory as the checkpoint left them
// (RunDirectory::Resume): the episodes after it are trained again, and their
// metrics rows with them.
void Resume(RunDirectory& run, Trainer& trainer, const TrainingPlan& plan, const TrainingHooks& hooks) {
  LoadCheckpoint(run.checkpoint(), trainer);
  // A resume with --set: the checkpoint, then config.yaml, carry the new
  // stages before anything trains, so a later plain resume goes on with them.
  if (plan.reconfigured) run.Reconfigure(trainer, plan.config_text);
  const RunDirectory::Resumed resumed = run.Resume(trainer, plan.config_text, plan.config);
  Say(hooks.info, "resumed from " + run.checkpoint() + " at stage " + std::to_string(trainer.stage()) +
                      ", episode " + std::to_string(trainer.episodes()));
  if (resumed.dropped_metrics_rows > 0) {
    Say(hooks.info, "dropped " + std::to_string(resumed.dropped_metrics_rows) + " row(s) of " + run.metrics() +
                        " past the checkpoint; those episodes are trained again");
  }
  if (resumed.dropped_best) {
    Say(hooks.info, "dropped best.ckpt and best.json: not a pair from a check the checkpoint covers");
  }
}

// One round of episodes. When a twin that can be lost (over DDS) is, waits
// for it to answer again, undoes the round and returns nothing: the round
// runs again exactly as it first would have.
std::vector<EpisodeReport> TrainRound(Trainer& trainer, const TrainingPlan& plan, bool reconnect,
                                      double reconnect_timeout, const TrainingHooks& hooks) {
  std::optional<RoundMark> mark;
  if (reconnect) mark.emplace(trainer);
  try {
    return trainer.TrainRound();
  } catch (const EnvironmentLost& e) {
    if (!reconnect) throw;
    Say(hooks.warn, std::string("lost a twin: ") + e.what() + "; waiting up to " +
                        util::FormatDouble(reconnect_timeout) + " s for it to answer again");
    const auto deadline =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(reconnect_timeout));
    for (Environment* env : plan.envs) env->Reconnect(deadline);
    mark->RollBack();
    Say(hooks.warn, "the twin answers again; episode " + std::to_string(trainer.episodes() + 1) +
                        " starts again from its reset (the interrupted round's transitions are dropped)");
    return {};
  }
}

// What the run has recorded so far: the pace, the best check.
struct Record {
  Clock::time_point start = Clock::now();
  std::int64_t steps = 0;
  double best_rmse = 0.0;
};

// A round's episodes into metrics.csv and the hooks, and the last stage's
// best check into best.ckpt.
void RecordRound(const std::vector<EpisodeReport>& round, const TrainingPlan& plan, Trainer& trainer,
                 RunDirectory& run, Record& record, const TrainingHooks& hooks) {
  const TrainingConfig& config = plan.config;
  for (const EpisodeReport& r : round) {
    record.steps += r.steps + r.evaluation_steps;
    TrainingProgress progress;
    progress.elapsed_seconds = std::chrono::duration<double>(Clock::now() - record.start).count();
    progress.steps_per_second = static_cast<double>(record.steps) / std::max(progress.elapsed_seconds, 1e-9);
    const StageConfig& sc = r.stage == 1 ? config.stage1 : config.stage2;
    // A round's episodes share its time: each costs a share of it.
    const double per_episode = r.seconds / static_cast<double>(round.size());
    progress.remaining_seconds =
        static_cast<double>(sc.max_episodes - r.stage_episode) * per_episode +
        (r.stage == 1 ? static_cast<double>(config.stage2.max_episodes) * per_episode * 4 : 0.0);
    run.AppendMetrics(r, progress.elapsed_seconds);
    if (hooks.episode) hooks.episode(r, progress);
    // A check that ended on a limit is no candidate, however small its error.
    if (r.stage == kLastStage && r.stage_episode >= config.stage2.min_episodes && r.evaluation_rmse >= 0.0 &&
        !r.evaluation_terminated && r.evaluation_rmse < record.best_rmse) {
      record.best_rmse = r.evaluation_rmse;
      run.SaveBest(trainer, plan.config_text, r);
    }
  }
}

// How the stage that just ended ended, said and written to stages.json.
void EndStage(int stage, const EpisodeReport& last, const TrainingPlan& plan, const Trainer& trainer,
              RunDirectory& run, const TrainingHooks& hooks) {
  const StageConfig& sc = last.stage == 1 ? plan.config.stage1 : plan.config.stage2;
  if (trainer.stage_endings().back() == StageEnding::kThreshold) {
    Say(hooks.info, "stage " + std::to_string(stage) + " reached its threshold (" +
                        util::FormatDouble(sc.threshold * 1e3) + " mm) after " + std::to_string(last.stage_episode) +
                        " episodes");
  } else {
    Say(hooks.warn, "stage " + std::to_string(stage) + " stopped on its episode limit (" +
                        std::to_string(sc.max_episodes) + ") without reaching " +
                        util::FormatDouble(sc.threshold * 1e3) + " mm" + " (last RMSE " +
                        Millimetres(last.position_rmse) + ")");
  }
  run.SaveStages(trainer, plan.config);
}

}  // namespace

TrainingOutcome RunTraining(const TrainingRunSpec& spec, EnvironmentProvider& environments,
                            const TrainingHooks& hooks, const std::atomic<bool>& stop) {
  RunDirectory run(spec.out);
  const TrainingPlan plan = PlanTraining(spec, run, environments, hooks);
  const TrainingConfig& config = plan.config;
  const std::vector<Environment*>& envs = plan.envs;
  Trainer trainer(config, plan.model, plan.fleet);
  if (spec.resume) Resume(run, trainer, plan, hooks);
  const std::string where = envs.size() == 1 ? "the " + envs.front()->Describe()
                                             : std::to_string(envs.size()) + " twins in lockstep (" +
                                                   envs.front()->Describe() + ", ...)";
  Say(hooks.info, "training on " + where + " (" + util::NameOf(config.mode) + " mode, seed " +
                      std::to_string(config.seed) + "), output in " + spec.out);
  Record record;
  record.best_rmse = run.BestRmse(spec.resume);
  int last_stage = trainer.stage();
  const bool reconnect = spec.reconnect_timeout > 0.0 &&
                         std::any_of(envs.begin(), envs.end(), [](const Environment* e) { return e->can_be_lost(); });
  while (!trainer.finished() && !stop.load()) {
    const int episodes_before = trainer.episodes();
    const std::vector<EpisodeReport> round = TrainRound(trainer, plan, reconnect, spec.reconnect_timeout, hooks);
    if (round.empty()) continue;  // a lost twin: the round runs again
    RecordRound(round, plan, trainer, run, record, hooks);
    if (trainer.stage() != last_stage) {
      EndStage(last_stage, round.back(), plan, trainer, run, hooks);
      last_stage = trainer.stage();
    }
    // Every checkpoint_every episodes: at the end of the round that reaches
    // the next multiple (each round ends with every twin between episodes).
    if (episodes_before / config.checkpoint_every != trainer.episodes() / config.checkpoint_every ||
        trainer.finished()) {
      run.SaveCheckpoints(trainer, plan.config_text);
    }
  }
  run.SaveCheckpoints(trainer, plan.config_text);
  run.SaveStages(trainer, config);
  SaveTiming(run.File("timing.json"), trainer, envs.size(),
             std::chrono::duration<double>(Clock::now() - record.start).count());
  for (std::size_t k = 0; k < envs.size(); ++k) envs[k]->ReleaseDisturbances(plan.held[k]);
  if (stop.load()) {
    Say(hooks.info, "stopped by signal after episode " + std::to_string(trainer.episodes()) +
                        "; resume with --resume");
    return TrainingOutcome::kStopped;
  }
  Say(hooks.info, "finished: " + std::to_string(trainer.episodes()) + " episodes, " +
                      std::to_string(trainer.total_steps()) + " env steps; policy in " + run.policy());
  return TrainingOutcome::kFinished;
}

}  // namespace armtwin::agent
