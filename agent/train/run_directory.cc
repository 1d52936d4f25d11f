#include "agent/train/run_directory.h"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <limits>
#include <vector>

#include <nlohmann/json.hpp>

#include "agent/train/run_files.h"
#include "util/schema_json.h"

#include "agent/train/checkpoint.h"
#include "sim/csv.h"
#include "util/file.h"
#include "util/format.h"
#include "util/schema_yaml.h"

namespace armtwin::agent {
namespace {

// A run file's struct, whole or not at all.
template <typename Record>
void WriteJsonFile(const std::string& path, const Record& record) {
  util::AtomicFile file(path);
  file.stream() << util::ToJsonObject(record).dump(2) << "\n";
  file.Commit();
}

BestCheck ReadBestCheck(const std::string& path) {
  BestCheck best;
  try {
    util::ReadFields(nlohmann::json::parse(util::ReadTextFile(path)), "", &best, util::JsonReadRules{true, true});
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  return best;
}

namespace fs = std::filesystem;

// A metrics.csv line's fields (numbers and names: no quoting).
std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t begin = 0;
  for (std::size_t comma; (comma = line.find(',', begin)) != std::string::npos; begin = comma + 1) {
    fields.push_back(line.substr(begin, comma - begin));
  }
  fields.push_back(line.substr(begin));
  return fields;
}

}  // namespace

RunDirectory::RunDirectory(std::string dir) : dir_(std::move(dir)) { fs::create_directories(dir_); }

std::string RunDirectory::File(const std::string& name) const { return (fs::path(dir_) / name).string(); }

void RunDirectory::StartFresh(const std::string& config_text, bool has_scenario) {
  util::RemoveStaleTemporaries(dir_);
  util::RemoveStaleTemporaries(File("fleet"));
  // The checkpoint first: once it is gone, a resume cannot take an old run's
  // state for this one's, wherever this start is killed.
  for (const std::string& old : {checkpoint(), policy(), best(), best_json(), stages(), File("timing.json"),
                                 File("fleet.yaml")}) {
    fs::remove(old);
  }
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
    util::AtomicFile copy(own);
    copy.stream() << util::ReadTextFile(given);
    copy.Commit();
  }
  return given;
}

double RunDirectory::BestRmse(bool resume) const {
  if (resume && fs::exists(best()) && fs::exists(best_json())) {
    return ReadBestCheck(best_json()).evaluation_rmse;
  }
  return std::numeric_limits<double>::infinity();
}

RunDirectory::Resumed RunDirectory::Resume(Trainer& trainer, const std::string& config_text,
                                           const TrainingConfig& config) {
  Resumed resumed;
  resumed.removed_temporaries = util::RemoveStaleTemporaries(dir_) + util::RemoveStaleTemporaries(File("fleet"));
  resumed.dropped_metrics_rows = KeepMetricsUpTo(trainer.episodes());
  // best.ckpt and best.json stand only as a pair from a check the checkpoint
  // covers. SaveBest drops best.json before it writes best.ckpt, so one
  // without the other, or a pair past the checkpoint, is a check of episodes
  // the resumed run trains again and finds again.
  const bool pair = fs::exists(best()) && fs::exists(best_json());
  const bool covered =
      pair && ReadBestCheck(best_json()).episode <= trainer.episodes();
  if (!covered && (fs::exists(best()) || fs::exists(best_json()))) {
    fs::remove(best_json());
    fs::remove(best());
    resumed.dropped_best = true;
  }
  // SaveCheckpoints writes policy.ckpt after checkpoint.ckpt: a kill between
  // them leaves an older policy.
  SaveCheckpoint(policy(), trainer, config_text, CheckpointKind::kPolicy);
  SaveStages(trainer, config);
  return resumed;
}

void RunDirectory::Reconfigure(Trainer& trainer, const std::string& config_text) {
  SaveCheckpoint(checkpoint(), trainer, config_text, CheckpointKind::kFull);
  util::AtomicFile config(File("config.yaml"));
  config.stream() << config_text;
  config.Commit();
}

int RunDirectory::KeepMetricsUpTo(int episodes) {
  const std::string text = fs::exists(metrics()) ? util::ReadTextFile(metrics()) : std::string();
  const std::size_t header_end = text.find('\n');
  // No whole header (a run killed before it was written): a fresh one.
  std::string kept =
      header_end == std::string::npos ? std::string(kMetricsHeader) + "\n" : text.substr(0, header_end + 1);
  const std::vector<std::string> columns = Fields(kept.substr(0, kept.size() - 1));
  const auto column = std::find(columns.begin(), columns.end(), "episode");
  if (column == columns.end()) throw std::runtime_error("'" + metrics() + "' has no column 'episode'");
  const std::size_t index = static_cast<std::size_t>(column - columns.begin());
  // The episode of a whole row (one that ends in a newline), or 0.
  const auto episode_of = [&](const std::string& line) {
    const std::vector<std::string> fields = Fields(line);
    if (index >= fields.size()) return 0;
    const std::string& field = fields[index];
    int episode = 0;
    const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), episode);
    return error == std::errc() && end == field.data() + field.size() ? episode : 0;
  };
  // Rows are in episode order: keep them up to the first that is torn or past
  // the checkpoint, and drop that one and every row after it.
  int dropped = 0;
  std::size_t begin = header_end == std::string::npos ? text.size() : header_end + 1;
  while (begin < text.size()) {
    const std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) {
      ++dropped;  // torn: the process died while writing it
      break;
    }
    const std::string line = text.substr(begin, end - begin);
    const int episode = episode_of(line);
    if (dropped > 0 || episode < 1 || episode > episodes) {
      ++dropped;
    } else {
      kept += line + "\n";
    }
    begin = end + 1;
  }
  if (kept != text) {
    util::AtomicFile file(metrics());
    file.stream() << kept;
    file.Commit();
  }
  return dropped;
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
  // best.json last, and never beside a best.ckpt it does not describe.
  fs::remove(best_json());
  SaveCheckpoint(best(), trainer, config_text, CheckpointKind::kPolicy);
  WriteJsonFile(best_json(), BestCheck{r.evaluation_rmse, r.episode, r.stage_episode});
}

void RunDirectory::SaveStages(const Trainer& trainer, const TrainingConfig& config) {
  StagesRecord record;
  record.finished = trainer.finished();
  for (std::size_t i = 0; i < trainer.stage_endings().size(); ++i) {
    const StageEnding ending = trainer.stage_endings()[i];
    const StageConfig& sc = i == 0 ? config.stage1 : config.stage2;
    record.stages.push_back({static_cast<int>(i) + 1, util::NameOf(ending), ending == StageEnding::kThreshold,
                             sc.threshold, sc.max_episodes});
  }
  WriteJsonFile(this->stages(), record);
}

void RunDirectory::SaveCheckpoints(Trainer& trainer, const std::string& config_text) {
  // The rows this checkpoint covers reach the disk before the checkpoint.
  if (metrics_.is_open()) util::SyncFile(metrics());
  SaveCheckpoint(checkpoint(), trainer, config_text, CheckpointKind::kFull);
  SaveCheckpoint(policy(), trainer, config_text, CheckpointKind::kPolicy);
}

}  // namespace armtwin::agent
