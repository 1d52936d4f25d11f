#include "agent/experiments/sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "agent/experiments/envelope_suite.h"
#include "agent/train/run_directory.h"
#include "agent/train/run_files.h"
#include "agent/train/training_config.h"
#include "sim/csv.h"
#include "util/file.h"
#include "util/schema_json.h"

namespace armtwin::agent {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A value's place in a goal's order, worst last: a null (never) is the worst.
double Rank(const std::optional<double>& v, const std::string& comparison) {
  const double inf = std::numeric_limits<double>::infinity();
  if (comparison == ">=") return v ? -*v : inf;
  return v ? *v : inf;
}

// The figures of a seed's goals, by id.
std::optional<double> GoalValue(const SweepSeed& s, const std::string& id) {
  for (const Goal& g : s.goals.goals) {
    if (g.id == id) return g.value;
  }
  return std::nullopt;
}

int GoalsMet(const SweepSeed& s) {
  const auto met = [](const Goal& g) { return g.met; };
  return static_cast<int>(std::count_if(s.goals.goals.begin(), s.goals.goals.end(), met));
}

// metrics.csv's training figures, and stages.json's endings when there is one.
SweepTraining ReadTraining(const RunDirectory& run) {
  SweepTraining t;
  t.run = run.dir();
  const Eigen::MatrixXd m =
      sim::ReadCsvColumns(run.metrics(), {"stage", "steps", "evaluation_steps", "wall_seconds"});
  int episodes[2] = {0, 0};
  double segment = 0.0;  // wall_seconds restarts with each resume
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    const int stage = static_cast<int>(m(i, 0));
    if (stage == 1 || stage == 2) ++episodes[stage - 1];
    t.training_steps += static_cast<std::int64_t>(m(i, 1));
    t.check_steps += static_cast<std::int64_t>(m(i, 2));
    if (m(i, 3) < segment) t.wall_seconds += segment;
    segment = m(i, 3);
  }
  t.wall_seconds += segment;
  StagesRecord record;
  if (fs::exists(run.stages())) {
    try {
      util::ReadFields(json::parse(util::ReadTextFile(run.stages())), "", &record, util::JsonReadRules{true, true});
    } catch (const std::exception& e) {
      throw std::runtime_error(run.stages() + ": " + e.what());
    }
  }
  for (int stage = 1; stage <= 2; ++stage) {
    SweepStage s{stage, episodes[stage - 1], std::nullopt, false};
    for (const StageRecord& entry : record.stages) {
      if (entry.stage != stage) continue;
      s.ending = entry.ending;
      s.reached_threshold = entry.reached_threshold;
    }
    if (s.episodes > 0 || s.ending) t.stages.push_back(s);
  }
  return t;
}

// A value as the table prints it, in its goal's unit: "0.412", "never".
std::string Number(const std::optional<double>& v, const std::string& unit) {
  if (!v) return "never";
  if (std::isinf(*v)) return *v > 0 ? "inf" : "-inf";
  char text[64];
  std::snprintf(text, sizeof(text), unit == "mm" || unit == "ratio" ? "%.3f" : "%.0f", *v);
  return text;
}

// 1234567 -> "1,234,567".
std::string Thousands(std::int64_t n) {
  std::string digits = std::to_string(n < 0 ? -n : n);
  for (int at = static_cast<int>(digits.size()) - 3; at > 0; at -= 3) digits.insert(static_cast<std::size_t>(at), ",");
  return n < 0 ? "-" + digits : digits;
}

// The goal's target: "<= 0.5 mm", or "<= per seed" when the seeds' differ.
std::string Target(const SweepRow& row) {
  const bool same = std::all_of(row.thresholds.begin(), row.thresholds.end(),
                                [&](double t) { return t == row.thresholds.front(); });
  return row.comparison + " " +
         (same ? FormatGoalThreshold(row.thresholds.front(), row.unit) : "per seed (" + row.unit + ")");
}

std::string StageText(const SweepStage& s) {
  std::string text = std::to_string(s.episodes) + (s.episodes == 1 ? " episode, " : " episodes, ");
  if (!s.ending || s.ending->empty()) return text + "ending not recorded";
  if (s.reached_threshold) return text + "reached its threshold";
  return text + *s.ending + (*s.ending == "episode limit" ? ": threshold NOT reached" : "");
}

}  // namespace

std::optional<double> SweepMedian(const std::vector<std::optional<double>>& values, const std::string& comparison) {
  if (values.empty()) return std::nullopt;
  std::vector<std::optional<double>> sorted = values;
  std::sort(sorted.begin(), sorted.end(), [&](const std::optional<double>& a, const std::optional<double>& b) {
    return Rank(a, comparison) < Rank(b, comparison);
  });
  const std::size_t n = sorted.size();
  if (n % 2 == 1) return sorted[n / 2];
  const std::optional<double>& low = sorted[n / 2 - 1];
  const std::optional<double>& high = sorted[n / 2];
  if (!low || !high) return std::nullopt;
  return (*low + *high) / 2.0;
}

std::optional<double> SweepWorst(const std::vector<std::optional<double>>& values, const std::string& comparison) {
  if (values.empty()) return std::nullopt;
  const auto better = [&](const std::optional<double>& a, const std::optional<double>& b) {
    return Rank(a, comparison) < Rank(b, comparison);
  };
  return *std::max_element(values.begin(), values.end(), better);
}

std::size_t MedianSeed(const std::vector<SweepSeed>& seeds) {
  if (seeds.empty()) throw std::invalid_argument("a sweep needs at least one seed");
  std::vector<std::size_t> order(seeds.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const int met_a = GoalsMet(seeds[a]), met_b = GoalsMet(seeds[b]);
    if (met_a != met_b) return met_a > met_b;
    const double helix_a = Rank(GoalValue(seeds[a], "helix3d"), "<=");
    const double helix_b = Rank(GoalValue(seeds[b], "helix3d"), "<=");
    if (helix_a != helix_b) return helix_a < helix_b;
    return seeds[a].name < seeds[b].name;
  });
  return order[(seeds.size() - 1) / 2];
}

SweepTable AggregateSweep(std::vector<SweepSeed> seeds) {
  if (seeds.empty()) throw std::invalid_argument("a sweep needs at least one seed");
  const std::vector<Goal>& first = seeds.front().goals.goals;
  SweepTable table;
  for (std::size_t i = 0; i < first.size(); ++i) {
    SweepRow row;
    row.id = first[i].id;
    row.description = first[i].description;
    row.comparison = first[i].comparison;
    row.unit = first[i].unit;
    for (const SweepSeed& s : seeds) {
      if (s.goals.goals.size() != first.size() || s.goals.goals[i].id != first[i].id) {
        throw std::invalid_argument("sweep: " + s.suite + " does not judge the same goals as " + seeds.front().suite);
      }
      const Goal& g = s.goals.goals[i];
      row.thresholds.push_back(g.threshold);
      row.values.push_back(g.value);
      row.seed_met.push_back(g.met);
      row.met += g.met ? 1 : 0;
    }
    row.of = static_cast<int>(seeds.size());
    row.median = SweepMedian(row.values, row.comparison);
    row.worst = SweepWorst(row.values, row.comparison);
    table.rows.push_back(row);
  }
  for (SweepSeed& s : seeds) {
    table.all_met += s.goals.all_met ? 1 : 0;
    s.goals_met = GoalsMet(s);
    s.goals_of = static_cast<int>(s.goals.goals.size());
  }
  table.median_seed = MedianSeed(seeds);
  table.median_seed_name = seeds[table.median_seed].name;
  table.seed_count = static_cast<int>(seeds.size());
  table.seeds = std::move(seeds);
  return table;
}

SweepSeed ReadSweepSeed(const std::string& suite_dir) {
  SweepSeed s;
  s.suite = suite_dir;
  s.goals = UpdateGoals(suite_dir);
  const fs::path parent = fs::weakly_canonical(fs::absolute(suite_dir)).parent_path();
  // The envelope suite beside it (scripts/run.sh's OUT/envelope): its goals too.
  const fs::path envelope = parent / "envelope" / "envelope.json";
  if (fs::exists(envelope)) {
    EnvelopeReport report;
    try {
      util::ReadFields(json::parse(util::ReadTextFile(envelope.string())), "", &report, util::JsonReadRules{true, true});
    } catch (const std::exception& e) {
      throw std::runtime_error(envelope.string() + ": " + e.what());
    }
    s.goals.goals.insert(s.goals.goals.end(), report.goals.begin(), report.goals.end());
    s.goals.all_met = s.goals.all_met && report.all_met;
  }
  // The late suite beside it (OUT/late): its goals, judged from its suite.json.
  const fs::path late = parent / "late";
  if (fs::exists(late / "suite.json")) {
    const GoalsReport report = UpdateGoals(late.string());
    s.goals.goals.insert(s.goals.goals.end(), report.goals.begin(), report.goals.end());
    s.goals.all_met = s.goals.all_met && report.all_met;
  }
  const fs::path train = parent / "train";
  if (fs::exists(train / "metrics.csv")) {
    const RunDirectory run(train.string());
    s.training = ReadTraining(run);
    s.seed = LoadTrainingConfig(run.File("config.yaml")).seed;
    s.name = "seed " + std::to_string(*s.seed);
  } else {
    s.name = parent.filename().string();
  }
  return s;
}

nlohmann::json SweepJson(const SweepTable& table) { return util::ToJsonObject(table); }

std::string SweepMarkdown(const SweepTable& table) {
  const std::size_t n = table.seeds.size();
  std::string md = "# Seed sweep: " + std::to_string(n) + " seed" + (n == 1 ? "" : "s") + "\n\n";
  for (const SweepSeed& s : table.seeds) md += "- " + s.name + ": `" + s.suite + "`\n";
  md += "\nMedian seed: **" + table.seeds[table.median_seed].name + "** (" + kMedianSeedRule + ").\n\n";
  md += "## Goals\n\nEach seed's figure in the goal's unit; \"(missed)\" marks a seed that misses the goal. "
        "Worst: the largest for \"<=\" and \"<\" goals, the smallest for \">=\"; never counts as the worst.\n\n";
  md += "| goal | target |";
  for (const SweepSeed& s : table.seeds) md += " " + s.name + " |";
  md += " median | worst | seeds meeting it |\n|---|---|";
  for (std::size_t i = 0; i < n; ++i) md += "---|";
  md += "---|---|---|\n";
  for (const SweepRow& row : table.rows) {
    md += "| " + row.id + " | " + Target(row) + " |";
    for (std::size_t i = 0; i < n; ++i) {
      md += " " + Number(row.values[i], row.unit) + (row.seed_met[i] ? "" : " (missed)") + " |";
    }
    md += " " + Number(row.median, row.unit) + " | " + Number(row.worst, row.unit) + " | " +
          std::to_string(row.met) + " of " + std::to_string(n) + " |\n";
  }
  md += "| all goals | every goal |";
  for (const SweepSeed& s : table.seeds) {
    md += " " + std::to_string(GoalsMet(s)) + " of " + std::to_string(s.goals.goals.size()) + " met |";
  }
  md += " | | " + std::to_string(table.all_met) + " of " + std::to_string(n) + " |\n\n";
  for (const SweepRow& row : table.rows) md += "- " + row.id + ": " + row.description + "\n";
  md += "\n## Training\n\n"
        "| seed | wall time | env steps (training) | env steps (checks) | stage 1 | stage 2 |\n"
        "|---|---|---|---|---|---|\n";
  for (const SweepSeed& s : table.seeds) {
    if (!s.training) {
      md += "| " + s.name + " | no training run beside the suite | | | | |\n";
      continue;
    }
    char wall[32];
    std::snprintf(wall, sizeof(wall), "%.0f s", s.training->wall_seconds);
    std::string stage_cells[2] = {"—", "—"};
    for (const SweepStage& st : s.training->stages) stage_cells[st.stage - 1] = StageText(st);
    md += "| " + s.name + " | " + wall + " | " + Thousands(s.training->training_steps) + " | " +
          Thousands(s.training->check_steps) + " | " + stage_cells[0] + " | " + stage_cells[1] + " |\n";
  }
  return md;
}

SweepTable RunSweep(const std::vector<std::string>& suite_dirs, const std::string& out) {
  std::vector<SweepSeed> seeds;
  for (const std::string& dir : suite_dirs) seeds.push_back(ReadSweepSeed(dir));
  SweepTable table = AggregateSweep(std::move(seeds));
  fs::create_directories(out);
  util::AtomicFile json_file((fs::path(out) / "sweep.json").string());
  json_file.stream() << SweepJson(table).dump(2) << "\n";
  json_file.Commit();
  util::AtomicFile md_file((fs::path(out) / "sweep.md").string());
  md_file.stream() << SweepMarkdown(table);
  md_file.Commit();
  return table;
}

}  // namespace armtwin::agent
