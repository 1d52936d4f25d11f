#pragma once

/// @file
/// A suite.json document made up for the goals' and the sweep's tests.

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace armtwin::agent::testing {

/// One controller's figures on a case: RMSE `rmse` m, the rest plausible.
inline nlohmann::json Result(double rmse) {
  return {{"position_rmse_m", rmse},       {"max_position_error_m", 3.0 * rmse}, {"steps", 4000},
          {"terminated", false},           {"limit_violation_steps", 0},         {"first_limit_violation_step", -1},
          {"max_joint_rate_rad_s", {1, 1, 1}}, {"first_limit_violation", ""},  {"dir", "cases/made-up"}};
}

/// A suite.json with every case the goals read, every goal met by the
/// policy, and every baseline worse than it where the goals compare them.
inline nlohmann::json GoodSuite() {
  nlohmann::json cases = nlohmann::json::array();
  const auto add = [&](const std::string& name, const std::string& group, double policy, double baselines) {
    nlohmann::json c = {{"name", name}, {"group", group}, {"trajectory", "helix3d"}};
    c["results"]["policy"] = Result(policy);
    for (const char* b : {"pd", "pid", "ctc", "ctc-dob"}) c["results"][b] = Result(baselines);
    cases.push_back(c);
  };
  add("circle2d", "tracking", 0.3e-3, 0.05e-3);
  add("helix3d", "tracking", 0.4e-3, 0.05e-3);
  add("circle3d", "shapes", 0.6e-3, 0.01e-3);
  add("curve3d", "shapes", 0.9e-3, 0.05e-3);
  add("curve2d", "shapes", 0.7e-3, 0.02e-3);
  add("impulse", "disturbance", 0.6e-3, 2.0e-3);
  add("constant", "disturbance", 0.7e-3, 1.5e-3);
  add("mismatch", "mismatch", 0.5e-3, 0.9e-3);
  for (auto& [controller, r] : cases[5]["results"].items()) {
    r["peak_in_window_m"] = controller == "policy" ? 30e-3 : 40e-3;
    r["rmse_outside_window_m"] = 0.5e-3;
    r["recovery_points"] = controller == "policy" ? 50 : 30;
  }
  return {{"suite", "paper"},
          {"policy", "runs/x/policy.ckpt"},
          {"environment", "in-process ODE twin"},
          {"controllers", {"policy", "pd", "pid", "ctc", "ctc-dob"}},
          {"cases", cases},
          {"largest_cycles_under_1mm", {{"policy", 17}, {"pd", 20}, {"pid", 20}, {"ctc", 20}, {"ctc-dob", 20}}},
          {"wall_seconds", 1.0}};
}

/// The results of `controller` on case `name` of `suite`, to change.
inline nlohmann::json& Results(nlohmann::json& suite, const std::string& name, const std::string& controller) {
  for (nlohmann::json& c : suite["cases"]) {
    if (c["name"] == name) return c["results"][controller];
  }
  throw std::logic_error("no case " + name);
}

}  // namespace armtwin::agent::testing
