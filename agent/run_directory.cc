#include "agent/run_directory.h"

#include <filesystem>
#include <limits>

#include <nlohmann/json.hpp>

#include "agent/checkpoint.h"
#include "sim/csv.h"
#include "sim/yaml_fields.h"
#include "util/file.h"
#include "util/format.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;

}  // namespace

RunDirectory::RunDirectory(std::string dir) : dir_(std::move(dir)) { fs::create_directories(dir_); }

std::string RunDirectory::File(const std::string& name) const { return (fs::path(dir_) / name).string(); }

void RunDirectory::StartFresh(const std::string& config_text, bool has_scenario) {
  fs::remove(best());
  fs::remove(best_json());
  fs::remove(stages());
  if (!has_scenario) fs::remove(scenario());
  util::AtomicFile config(File("config.yaml"));
  config.stream() << config_text;
  config.Commit();
  util::AtomicFile header(metrics());
  header.stream() << kMetricsHeader << "\n";
  header.Commit();
}

std::string RunDirectory::AdoptScenario(const std::string& given, bool resume) {
  const std::string own = scenario();
  if (given.empty()) return resume && fs::exists(own) ? own : std::string();
  if (!fs::exists(own) || !fs::equivalent(given, own)) {
    fs::copy_file(given, own, fs::copy_options::overwrite_existing);
  }
  return given;
}

double RunDirectory::BestRmse(bool resume) const {
  if (resume && fs::exists(best()) && fs::exists(best_json())) {
    return nlohmann::json::parse(util::ReadTextFile(best_json())).at("evaluation_rmse_m").get<double>();
  }
  return std::numeric_limits<double>::infinity();
}

void RunDirectory::AppendMetrics(const EpisodeReport& r, double wall_seconds) {
  if (!metrics_.is_open()) metrics_.open(metrics(), std::ios::app);
  metrics_ << r.stage << ',' << r.episode << ',' << r.stage_episode << ',' << r.steps << ',' << r.total_steps << ','
           << util::FormatDouble(r.position_rmse) << ',' << util::FormatDouble(r.max_position_error) << ','
           << util::FormatDouble(r.return1) << ',' << util::FormatDouble(r.return2) << ',' << (r.terminated ? 1 : 0)
           << ',' << util::FormatDouble(r.seconds) << ',' << util::FormatDouble(wall_seconds) << ','
           << (r.evaluation_rmse >= 0.0 ? util::FormatDouble(r.evaluation_rmse) : std::string()) << ','
           << r.evaluation_steps << ',' << r.twin << '\n';
  metrics_.flush();
  if (!metrics_) throw std::runtime_error("cannot append to '" + metrics() + "'");
}

void RunDirectory::SaveBest(Trainer& trainer, const std::string& config_text, const EpisodeReport& r) {
  SaveCheckpoint(best(), trainer, config_text, CheckpointKind::kPolicy);
  util::AtomicFile file(best_json());
  file.stream() << nlohmann::json{{"evaluation_rmse_m", r.evaluation_rmse},
                                  {"episode", r.episode},
                                  {"stage_episode", r.stage_episode}}
                       .dump(2)
                << "\n";
  file.Commit();
}

void RunDirectory::SaveStages(const Trainer& trainer, const TrainingConfig& config) {
  nlohmann::json stages = nlohmann::json::array();
  for (std::size_t i = 0; i < trainer.stage_endings().size(); ++i) {
    const StageEnding ending = trainer.stage_endings()[i];
    const StageConfig& sc = i == 0 ? config.stage1 : config.stage2;
    stages.push_back({{"stage", i + 1},
                      {"ending", sim::NameOf(ending)},
                      {"reached_threshold", ending == StageEnding::kThreshold},
                      {"threshold_m", sc.threshold},
                      {"max_episodes", sc.max_episodes}});
  }
  util::AtomicFile file(this->stages());
  file.stream() << nlohmann::json{{"finished", trainer.finished()}, {"stages", stages}}.dump(2) << "\n";
  file.Commit();
}

void RunDirectory::SaveCheckpoints(Trainer& trainer, const std::string& config_text) {
  SaveCheckpoint(checkpoint(), trainer, config_text, CheckpointKind::kFull);
  SaveCheckpoint(policy(), trainer, config_text, CheckpointKind::kPolicy);
}

}  // namespace armtwin::agent
