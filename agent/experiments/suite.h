#pragma once

/// @file
/// The paper suite: every case of the paper's evaluation (tracking on the
/// training paths, the Fig. 6 shapes, the Fig. 7 impulse and Fig. 8
/// constant disturbances, a drifted twin, and the Figs. 9–10 frequency
/// sweep) for a policy, when given, and the classical baselines, each case
/// an Evaluate() into OUT/cases/CASE/CONTROLLER/, and the figures in
/// OUT/suite.json: a SuiteReport (agent/experiments/suite_report.h has its
/// keys; docs/schema/suite.schema.json is their schema).
///
/// A case's disturbances come from a scenario file of the scenarios
/// directory (scenarios/ in the source tree, share/armtwin/scenarios when
/// installed), copied into OUT/scenarios/CASE.yaml as it ran.
///
/// With a policy, the suite also writes OUT/goals.json: the policy's goals
/// judged from suite.json's figures, and the baselines that do better on
/// the disturbed and drifted cases (agent/experiments/goals.h has the goals and the
/// format; `agent_service goals OUT` prints them).

#include <functional>
#include <optional>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "agent/experiments/evaluation.h"
#include "agent/experiments/suite_report.h"
#include "sim/types.h"

namespace armtwin::agent {

/// One case of a suite.
struct SuiteCase {
  /// Unique within the suite: the directory OUT/cases/NAME.
  std::string name;
  /// "tracking", "shapes", "disturbance", "mismatch" or "frequency".
  std::string group;
  /// The reference (sim::MakeTrajectory name).
  std::string trajectory;
  /// Scenario file name in the scenarios directory; empty: undisturbed.
  std::string scenario_file;
  /// A drifted twin: links this much heavier.
  std::optional<sim::Vector3> mass_scale;
  /// Frequency cases: the trajectory's cycles per rotation (0 otherwise).
  int cycles = 0;
  /// Measure the scenario's last finite window (MeasureWindow): the peak
  /// in it, the RMSE outside it, and the recovery after it.
  bool measure_recovery = false;
  /// Also report the RMSE over the states from this step on
  /// (rmse_from_step_m); −1: not.
  std::int64_t rmse_from_step = -1;
};

/// `errors`: (step, tip error in m) of every state after the start, in
/// order; the window acts during periods [start, end).
WindowFigures MeasureWindow(const std::vector<std::pair<std::int64_t, double>>& errors, std::int64_t start,
                            std::int64_t end, double goal = 1e-3, int hold = 50);

/// The paper suite's cases, in order: circle2d, helix3d, circle3d,
/// curve3d, curve2d, impulse (fig7_impulse.yaml on helix3d: peak in the
/// window, RMSE outside it, recovery_points), constant (fig8_constant.yaml
/// on helix3d, with the RMSE from point 500 on), mismatch (helix3d, links ×
/// 1.2), and cycles_1 … cycles_20 (largest_cycles_under_1mm: the largest N
/// with every N' ≤ N under 1 mm).
std::vector<SuiteCase> PaperSuite();

/// The late suite: the paper suite's helix3d, circle2d, circle3d, curve3d,
/// curve2d and constant cases, each one control period late unless a delay
/// is given (SuiteSpec::command_delay): a policy that tracks on time must
/// also hold a period of delay, as on a real arm behind a network or a slow
/// computer. Its goals are the late_* ones (agent/experiments/goals.h).
std::vector<SuiteCase> LateSuite();

/// The suites by name: "paper", "late".
std::vector<SuiteCase> SuiteByName(const std::string& name);

/// The scenarios directory next to the executables when installed
/// (BIN/../share/armtwin/scenarios or BIN/../scenarios), else the source
/// tree's.
std::string DefaultScenariosDir();

/// What to run.
struct SuiteSpec {
  /// The suite's name (SuiteByName).
  std::string suite = "paper";
  /// A trained policy to evaluate beside the baselines; empty: baselines only.
  std::string policy;
  /// Gains of the baselines (EvaluationSpec::gains_path).
  std::string gains_path;
  /// The twin's arm: and twin: sections for every case, in-process
  /// (EvaluationSpec::twin_config_path); empty: the policy's, else the
  /// defaults.
  std::string twin_config_path;
  /// Where the cases' scenario files are; empty: DefaultScenariosDir().
  std::string scenarios_dir;
  /// Only these cases (their names), in the suite's order; empty: all. A
  /// part of the suite judges no goals (goals.json needs every case).
  std::vector<std::string> cases;
  /// Output directory.
  std::string out;
  /// Every evaluation's command delay, s (EvaluationSpec::command_delay);
  /// nothing: the twins' own, and for the late suite one control period of
  /// the twin's config. suite.json records it (command_delay_s).
  std::optional<double> command_delay;
};

/// Runs every case for the policy (when given) and the baselines
/// (sim::ControllerNames(): pd, pid, ctc, ctc-dob), and writes
/// OUT/suite.json, and with a policy OUT/goals.json. The environment must
/// hold no disturbance at the start (each case sets its own). `progress` is
/// told of every evaluation as it ends.
void RunSuite(const SuiteSpec& spec, EnvironmentProvider& environments,
              const std::function<void(const EvaluationSpec&, const EvaluationResult&)>& progress = nullptr);

/// The same spread over several twins, one provider each: a thread per
/// twin takes the next evaluation (case × controller) in the suite's order
/// until none is left. Every evaluation starts from its own reset and
/// holds only its own disturbances, so which twin runs it changes nothing:
/// suite.json (but its `environment`, which names every twin, and its wall
/// time), goals.json and every case's trace.csv are those of a one-twin
/// run. `progress` is called from one thread at a time, in the order the
/// evaluations end.
void RunSuite(const SuiteSpec& spec, const std::vector<EnvironmentProvider*>& twins,
              const std::function<void(const EvaluationSpec&, const EvaluationResult&)>& progress = nullptr);

}  // namespace armtwin::agent
