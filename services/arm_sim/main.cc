// arm_sim: open-loop replay of a torque sequence on the ODE or the analytic
// twin. IN.csv (tau1,tau2,tau3, one row per control period) → OUT.csv
// (step,t,q1,q2,q3,qd1,qd2,qd3,x,y,z; row 0 the initial state).

#include <cmath>
#include <exception>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "services/cli.h"
#include "services/cli_parse.h"
#include "sim/analytic_twin.h"
#include "sim/arm_model.h"
#include "sim/ode_twin.h"
#include "sim/replay.h"
#include "sim/twin.h"

namespace armtwin::services {
namespace {

int Run(int argc, char** argv) {
  CLI::App app{"arm_sim: replay a torque sequence open loop on the arm twin"};
  std::string torques_path, out_path, model_name = "ode", q0_text, qd0_text, config_path;
  double control_period = 0.0, ode_step = 0.0;
  app.add_option("--torques", torques_path, "input CSV with header tau1,tau2,tau3 (N*m), one row per control period")
      ->required();
  app.add_option("--out", out_path, "output CSV: step,t,q1,q2,q3,qd1,qd2,qd3,x,y,z")->required();
  app.add_option("--model", model_name, "twin to run: ode or analytic (RK4)")
      ->check(CLI::IsMember({"ode", "analytic"}));
  app.add_option("--q0", q0_text, "initial joint angles a,b,c in rad (default: hanging, 0,-pi/2,0)");
  app.add_option("--qd0", qd0_text, "initial joint rates a,b,c in rad/s (default: 0,0,0)");
  app.add_option("--control-period", control_period, "control period in s (default: config, 0.01)");
  app.add_option("--ode-step", ode_step, "integration step in s (default: config, 0.00025)");
  app.add_option("--config", config_path, "YAML file with arm: and twin: sections");
  if (const auto code = ParseCommandLine(app, argc, argv)) return *code;

  sim::ArmModel model;
  sim::TwinConfig config;
  if (!config_path.empty()) {
    model = sim::LoadArmModel(config_path);
    config = sim::LoadTwinConfig(config_path);
  }
  if (app.count("--control-period") > 0) config.control_period = control_period;
  if (app.count("--ode-step") > 0) config.ode_step = ode_step;
  sim::Validate(config);

  const sim::Vector3 q0 = ParseVector3(q0_text, "--q0", sim::HangingPose());
  const sim::Vector3 qd0 = ParseVector3(qd0_text, "--qd0", sim::Vector3::Zero());
  const std::vector<sim::Vector3> torques = sim::ReadTorqueCsv(torques_path);

  std::unique_ptr<sim::ArmTwin> twin;
  if (model_name == "ode") {
    twin = std::make_unique<sim::OdeTwin>(model, config);
  } else {
    twin = std::make_unique<sim::AnalyticTwin>(model, config);
  }
  const auto states = sim::ReplayOpenLoop(*twin, torques, q0, qd0);
  sim::WriteStateCsv(out_path, states);
  std::cout << "arm_sim: " << torques.size() << " periods on the " << model_name << " twin -> "
            << out_path << "\n";
  return 0;
}

}  // namespace
}  // namespace armtwin::services

int main(int argc, char** argv) {
  try {
    return armtwin::services::Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "arm_sim: error: " << e.what() << "\n";
    return 1;
  }
}
