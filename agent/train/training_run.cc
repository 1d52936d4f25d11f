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
#include "agent/train/trainer.h"
#include "agent/train/training_config.h"
#include "sim/csv.h"
#include "sim/scenario.h"
#include "util/file.h"
#include "util/format.h"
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
  const TrainerTimes& t = trainer.times();
  const nlohmann::json timing = {
      {"twins", twins},
      {"wall_seconds", wall_seconds},
      {"lockstep_steps", t.lockstep_steps},
      {"env_steps", t.env_steps},
      {"seconds", {{"act", t.act}, {"send", t.send}, {"update", t.update}, {"receive", t.receive},
                   {"observe", t.observe}}},
      {"updates", {{"pair1", trainer.pair1().updates()}, {"pair2", trainer.pair2().updates()}}},
  };
  util::AtomicFile out(path);
  out.stream() << timing.dump(2) << "\n";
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

TrainingOutcome RunTraining(const TrainingRunSpec& spec, EnvironmentProvider& environments,
                            const TrainingHooks& hooks, const std::atomic<bool>& stop) {
  RunDirectory run(spec.out);
  // On resume the run's own config wins: it is what the networks were made from.
  std::string config_text = spec.resume ? ReadCheckpointConfig(run.checkpoint()) : util::ReadTextFile(spec.config_path);
  // The run's config.yaml and checkpoints carry the seed it ran with.
  if (spec.seed) config_text = WithSeed(config_text, *spec.seed);
  for (const std::string& assignment : spec.set) config_text = WithValue(config_text, assignment);
  const TrainingConfig config = ParseTrainingConfig(config_text);
  const sim::ArmModel model = sim::ParseArmModel(config_text);
  const sim::TwinConfig twin_config = sim::ParseTwinConfig(config_text);
  if (!spec.resume) run.StartFresh(config_text, !spec.scenario.empty());
  // The training disturbances: --scenario (kept in the run, which a resumed
  // run reads again), and whatever else the twin holds (--wait-disturbances).
  const std::string scenario_path = run.AdoptScenario(spec.scenario, spec.resume);
  std::vector<sim::NamedDisturbance> disturbances;
  if (!scenario_path.empty()) disturbances = sim::LoadScenario(scenario_path, model.max_disturbance);
  const std::vector<Environment*> envs = environments.GetFleet(model, twin_config);
  // The fleet's own settings: given, or on resume the run's.
  std::vector<FleetMember> members = spec.fleet;
  if (members.empty() && spec.resume && std::filesystem::exists(run.File("fleet.yaml"))) {
    members = LoadFleet(run.File("fleet.yaml"));
  }
  if (!members.empty() && members.size() != envs.size()) {
    throw std::invalid_argument("the fleet names " + std::to_string(members.size()) + " twins, the run has " +
                                std::to_string(envs.size()));
  }
  if (members.empty()) members.resize(envs.size());
  if (envs.size() > 1 || HasOwnSettings(members)) members = KeepFleet(run.dir(), members);
  std::vector<std::vector<sim::NamedDisturbance>> held(envs.size());
  std::vector<FleetTwin> fleet;
  for (std::size_t k = 0; k < envs.size(); ++k) {
    Environment& env = *envs[k];
    held[k] = members[k].scenario.empty() ? disturbances : sim::LoadScenario(members[k].scenario, model.max_disturbance);
    env.HoldDisturbances(held[k]);
    if (spec.wait_disturbances > 0) {
      env.AwaitHeldDisturbances(static_cast<std::size_t>(spec.wait_disturbances), true, "--wait-disturbances");
    }
    Say(hooks.info, "the " + env.Describe() + " holds " + std::to_string(env.held_disturbances()) +
                        " disturbance(s)");
    fleet.push_back({&env, members[k].ModelOptionsFor(model)});
  }
  Trainer trainer(config, model, fleet);
  if (spec.resume) {
    LoadCheckpoint(run.checkpoint(), trainer);
    // The run directory as the checkpoint left it (RunDirectory::Resume): the
    // episodes after it are trained again, and their metrics rows with them.
    const RunDirectory::Resumed resumed = run.Resume(trainer, config_text, config);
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
  const std::string where = envs.size() == 1 ? "the " + envs.front()->Describe()
                                             : std::to_string(envs.size()) + " twins in lockstep (" +
                                                   envs.front()->Describe() + ", ...)";
  Say(hooks.info, "training on " + where + " (" + util::NameOf(config.mode) + " mode, seed " +
                      std::to_string(config.seed) + "), output in " + spec.out);
  double best_rmse = run.BestRmse(spec.resume);
  const auto start = Clock::now();
  std::int64_t steps_since_start = 0;
  int last_stage = trainer.stage();
  const bool reconnect = spec.reconnect_timeout > 0.0 &&
                         std::any_of(envs.begin(), envs.end(), [](const Environment* e) { return e->can_be_lost(); });
  while (!trainer.finished() && !stop.load()) {
    const int episodes_before = trainer.episodes();
    std::vector<EpisodeReport> round;
    {
      // Only a twin that can be lost (over DDS) needs the round kept.
      std::optional<RoundMark> mark;
      if (reconnect) mark.emplace(trainer);
      try {
        round = trainer.TrainRound();
      } catch (const EnvironmentLost& e) {
        if (!reconnect) throw;
        Say(hooks.warn, std::string("lost a twin: ") + e.what() + "; waiting up to " +
                            util::FormatDouble(spec.reconnect_timeout) + " s for it to answer again");
        const auto deadline =
            Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(spec.reconnect_timeout));
        for (Environment* env : envs) env->Reconnect(deadline);
        mark->RollBack();
        Say(hooks.warn, "the twin answers again; episode " + std::to_string(trainer.episodes() + 1) +
                            " starts again from its reset (the interrupted round's transitions are dropped)");
        continue;
      }
    }
    for (const EpisodeReport& r : round) {
      steps_since_start += r.steps + r.evaluation_steps;
      TrainingProgress progress;
      progress.elapsed_seconds = std::chrono::duration<double>(Clock::now() - start).count();
      progress.steps_per_second = static_cast<double>(steps_since_start) / std::max(progress.elapsed_seconds, 1e-9);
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
          !r.evaluation_terminated && r.evaluation_rmse < best_rmse) {
        best_rmse = r.evaluation_rmse;
        run.SaveBest(trainer, config_text, r);
      }
    }
    const EpisodeReport& r = round.back();
    if (trainer.stage() != last_stage) {
      const StageConfig& sc = r.stage == 1 ? config.stage1 : config.stage2;
      if (trainer.stage_endings().back() == StageEnding::kThreshold) {
        Say(hooks.info, "stage " + std::to_string(last_stage) + " reached its threshold (" +
                            util::FormatDouble(sc.threshold * 1e3) + " mm) after " + std::to_string(r.stage_episode) + " episodes");
      } else {
        Say(hooks.warn, "stage " + std::to_string(last_stage) + " stopped on its episode limit (" +
                            std::to_string(sc.max_episodes) + ") without reaching " + util::FormatDouble(sc.threshold * 1e3) + " mm" +
                            " (last RMSE " + Millimetres(r.position_rmse) + ")");
      }
      last_stage = trainer.stage();
      run.SaveStages(trainer, config);
    }
    // Every checkpoint_every episodes: at the end of the round that reaches
    // the next multiple (each round ends with every twin between episodes).
    if (episodes_before / config.checkpoint_every != trainer.episodes() / config.checkpoint_every ||
        trainer.finished()) {
      run.SaveCheckpoints(trainer, config_text);
    }
  }
  run.SaveCheckpoints(trainer, config_text);
  run.SaveStages(trainer, config);
  SaveTiming(run.File("timing.json"), trainer, envs.size(),
             std::chrono::duration<double>(Clock::now() - start).count());
  for (std::size_t k = 0; k < envs.size(); ++k) envs[k]->ReleaseDisturbances(held[k]);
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
