#pragma once

/// @file
/// Evaluation: one deterministic episode of a trained policy or of a
/// classical controller on a reference trajectory, optionally under a
/// disturbance scenario and on a drifted twin, written to a directory:
///
///   OUT/trace.csv     every step: step, desired and actual tip position
///                     (m), position_error_m, joint errors e1..e3 (rad),
///                     applied torques tau1..tau3 (N·m), the disturbance as
///                     joint torques dist1..dist3 (N·m)
///   OUT/summary.json  an EvaluationSummary (below): the episode's figures
///                     (position_rmse_m, max_position_error_m, steps,
///                     terminated, the limits' figures, ...) and what ran
///                     (trajectory, scenario, environment, controller,
///                     policy, mass_scale, wall_seconds)
///
/// A deployment (EvaluationSpec::deployed: a policy against a realtime twin,
/// agent_service deploy) adds to each trace row the command the period
/// applied: command_step (the state it answered), command_latency_s (that
/// state written -> the command received by the twin, s; -1 when unknown)
/// and command_stale (1 when the period held an older command); and to the
/// summary: deployed, control_period_s, agent_delay_s,
/// command_latency_p50_s, command_latency_p99_s, command_latency_max_s,
/// stale_periods, states_missed (states that never reached the agent).
///
/// The environment is asked for through an EnvironmentProvider
/// (agent/task/environment.h), so the same code evaluates in-process and
/// against a twin over DDS.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/task/environment.h"
#include "agent/task/episode.h"
#include "sim/controllers.h"
#include "sim/types.h"

namespace armtwin::agent {

/// What to evaluate (agent_service evaluate's options).
struct EvaluationSpec {
  /// "policy" (a trained one, from `policy`) or a built-in controller
  /// (sim::ControllerNames()).
  std::string controller = "policy";
  /// Checkpoint of the policy, for "policy" only.
  std::string policy;
  /// YAML with a `controller:` section (sim::ParseControllerGains), for
  /// the built-in controllers only; empty: their defaults.
  std::string gains_path;
  /// A trajectory name (sim::MakeTrajectory), or a CSV of t,x,y,z.
  std::string trajectory;
  std::string trajectory_file;
  /// YAML with arm: and twin: sections for the in-process twin and the
  /// trajectory; empty: the policy's own config, else Table I's arm.
  std::string twin_config_path;
  /// Disturbance scenario YAML (sim/scenario.h); empty: none.
  std::string scenario;
  /// Links this much heavier than the arm's (a drifted twin), applied at
  /// the episode's reset (EpisodeStart::model_options).
  std::optional<sim::Vector3> mass_scale;
  /// The twin's command delay for the episode, s (sim::TwinConfig::
  /// command_delay), asked for at its reset; nothing: the twin's own.
  std::optional<double> command_delay;
  /// Output directory.
  std::string out;
  /// Refuse to run when the twin holds a disturbance this evaluation did
  /// not bring (one left by another client): a suite's cases always do.
  bool require_calm = false;
  /// What progress lines call this evaluation: a suite's case ("impulse",
  /// "envelope 0007"); empty: the trajectory names it.
  std::string label;
  /// The environment is a realtime twin (deploy): the files gain the
  /// command timing, and `agent_delay` (s) is the delay a test added to
  /// each command, reported.
  bool deployed = false;
  double agent_delay = 0.0;
};

/// The arm and integration an evaluation asks its environment for, and
/// evaluates against (trajectory, limits): --twin-config's, else the
/// policy's own config's, else Table I's (mass_scale not applied: the
/// reset asks for it).
struct EvaluationTwin {
  sim::ArmModel model;
  sim::TwinConfig config;
};
EvaluationTwin TwinOf(const EvaluationSpec& spec);
/// The same, given the policy's config text (empty for a baseline).
EvaluationTwin TwinOf(const EvaluationSpec& spec, const std::string& policy_config);

/// A deployment's command timing.
struct CommandFigures {
  /// s, over the rows whose latency is known; -1 when none is.
  double latency_p50 = -1.0, latency_p99 = -1.0, latency_max = -1.0;
  std::int64_t stale_periods = 0;
  std::int64_t states_missed = 0;
};

/// A disturbance that acted in an evaluation's episode, as the twin
/// reported holding it (summary.json's "disturbances").
struct DisturbanceRecord {
  std::string id;
  /// sim::DisturbanceTarget's and sim::DisturbanceShape's words.
  std::string kind;
  std::string shape;
  /// The window, [start_step, end_step); -1: to the episode's end.
  std::int64_t start_step = 0;
  std::int64_t end_step = 0;
  std::vector<double> values;
  /// Who published it (its DDS participant's name; "" in-process or when
  /// the twin did not know).
  std::string publisher;
  /// Whether this evaluation brought it (its scenario's); false: a load
  /// another client left on the twin.
  bool brought = false;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("id", &id);
    a->Visit("kind", &kind);
    a->Visit("shape", &shape);
    a->Visit("start_step", &start_step);
    a->Visit("end_step", &end_step);
    a->Visit("values", &values);
    a->Visit("publisher", &publisher);
    a->Visit("brought", &brought);
  }
};

/// What an evaluation did.
struct EvaluationResult {
  EpisodeReport report;
  /// The trajectory's name, and the environment's Describe().
  std::string trajectory;
  std::string environment;
  /// A deployment's command timing, as its summary.json has it.
  using CommandFigures = agent::CommandFigures;
  std::optional<CommandFigures> commands;
  /// summary.json's disturbances: every one the twin held in the episode.
  std::vector<DisturbanceRecord> disturbances;
};

/// The records of loads the evaluation did not bring.
std::vector<DisturbanceRecord> Foreign(const std::vector<DisturbanceRecord>& records);
/// Records in words, for a message: "'fig7' ee_wrench impulse steps [500,
/// 550) from disturbance_service, ...".
std::string Listed(const std::vector<DisturbanceRecord>& records);

/// A deployment's part of summary.json.
struct DeploymentSummary {
  bool deployed = true;
  double control_period = 0.0;  // s
  double agent_delay = 0.0;     // s
  CommandFigures commands;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("deployed", &deployed);
    a->Visit("control_period_s", &control_period);
    a->Visit("agent_delay_s", &agent_delay);
    a->Visit("command_latency_p50_s", &commands.latency_p50);
    a->Visit("command_latency_p99_s", &commands.latency_p99);
    a->Visit("command_latency_max_s", &commands.latency_max);
    a->Visit("stale_periods", &commands.stale_periods);
    a->Visit("states_missed", &commands.states_missed);
  }
};

/// OUT/summary.json: the episode's figures and what ran
/// (docs/schema/summary.schema.json).
struct EvaluationSummary {
  EpisodeReport episode;
  std::string trajectory;
  /// The scenario file; empty: undisturbed.
  std::string scenario;
  std::string environment;
  std::string controller;
  /// The policy's checkpoint; empty for a baseline.
  std::string policy;
  sim::Vector3 mass_scale = sim::Vector3::Ones();
  double wall_seconds = 0.0;
  std::optional<DeploymentSummary> deployment;
  /// Every disturbance the twin held in the episode, whoever brought it,
  /// and how many of them this evaluation did not bring.
  std::vector<DisturbanceRecord> disturbances;
  int foreign_disturbances = 0;

  template <typename Archive>
  void Serialize(Archive* a) {
    episode.Serialize(a);
    a->Visit("trajectory", &trajectory);
    a->Visit("scenario", &scenario);
    a->Visit("environment", &environment);
    a->Visit("controller", &controller);
    a->Visit("policy", &policy);
    a->Visit("mass_scale", &mass_scale);
    a->Visit("wall_seconds", &wall_seconds);
    a->Visit("disturbances", &disturbances);
    a->Visit("foreign_disturbances", &foreign_disturbances);
    a->Inline("deployed", &deployment);
  }
};

/// Runs `spec`: holds the scenario's disturbances for the episode and
/// releases them after, writes OUT/trace.csv and OUT/summary.json (each
/// complete or not at all). `observe`, when given, sees every step as the
/// trace does.
/// @throws std::invalid_argument for inconsistent options (a policy for a
///   baseline, gains for a policy, an unknown controller), and whatever the
///   environment throws.
EvaluationResult Evaluate(const EvaluationSpec& spec, EnvironmentProvider& environments,
                          const std::function<void(const TraceRow&)>& observe = nullptr);

/// One deterministic episode of `controller` (Reset() first) on `trajectory`
/// in `env`, through RunEvaluation: for a law of one's own. Its torque is
/// held within ±model.torque_limit, where the twin saturates it. `start`
/// gives the episode's id, flag and model options.
EpisodeReport EvaluateController(Environment& env, const sim::ArmModel& model, const sim::Trajectory& trajectory,
                                 sim::Controller& controller, const EpisodeStart& start,
                                 const std::function<void(const TraceRow&)>& trace = nullptr);

}  // namespace armtwin::agent
