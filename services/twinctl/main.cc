// twinctl: the command-line DDS client of armtwin's twins.
//   twinctl disturb --twin arm0 (--joint-torque a,b,c | --ee-wrench fx,fy,fz,tx,ty,tz)
//                   (--steps FROM:TO | --now --duration S) [--id NAME] [--shape ...] [--hold-steps N]
//   twinctl cancel  --twin arm0 (--id NAME | --all)
//   twinctl replay  --twin arm0 --torques IN.csv --out OUT.csv [--q0 a,b,c] [--qd0 a,b,c]
//   twinctl watch   [--twin arm0] [--count N] [--timeout S]
//   twinctl list    [--timeout S]
//   twinctl wait    --twin arm0 [--disturbances N] [--timeout S]
// Every subcommand takes --domain N, --timeout S, --security DIR and --role R
// (docs/tools.md). What each does is services/twinctl/twinctl.h's; this file
// declares one struct per subcommand, its options and its Run.
// Exit codes: 0 done; 1 bad input, or the twin rejected it; 2 no twin
// answered (or it did not acknowledge); 3 the twin answered but did
// not reach what was awaited within the timeout (wait), or holds no such
// disturbance (cancel); 4 DDS Security refused it.

#include <unistd.h>

#include <cstdint>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "services/cli.h"
#include "services/cli_parse.h"
#include "services/protocol/convert.h"
#include "services/protocol/twin_client.h"
#include "services/twinctl/twinctl.h"
#include "sim/disturbance.h"
#include "sim/id.h"

namespace armtwin::services {
namespace {

struct DisturbCommand {
  Common common;
  std::string joint_torque, ee_wrench, steps, id, shape;
  bool now = false;
  double duration = 0.0, frequency = 0.0, phase = 0.0;
  std::uint64_t seed = 0, hold_steps = 0;
  CLI::App* app = nullptr;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("disturb", "apply a disturbance to a twin");
    AddCommon(app, &common);
    auto* jt = app->add_option("--joint-torque", joint_torque, "joint torques a,b,c in N*m");
    jt->excludes(app->add_option("--ee-wrench", ee_wrench, "end-effector wrench fx,fy,fz,tx,ty,tz (N, N*m, world)"));
    auto* st = app->add_option("--steps", steps, "window FROM:TO of control steps ([FROM, TO), TO empty: to the end)");
    st->excludes(app->add_flag("--now", now, "start at the twin's current step"));
    app->add_option("--duration", duration, "with --now: seconds the disturbance lasts");
    app->add_option("--id", id, "disturbance id (default twinctl-<pid>), to cancel or replace it");
    std::vector<std::string> shapes;
    for (const auto& n : Names(sim::DisturbanceShape{})) shapes.push_back(n.name);
    app->add_option("--shape", shape, util::Alternatives<sim::DisturbanceShape>() +
                                          " (default: impulse for a bounded window)")
        ->check(CLI::IsMember(shapes));
    app->add_option("--frequency", frequency, "sine frequency in Hz");
    app->add_option("--phase", phase, "sine phase in rad");
    app->add_option("--seed", seed, "random generator seed");
    app->add_option("--hold-steps", hold_steps, "random_hold: control steps each random value is held");
  }

  // The options as the one DisturbanceRequest every door fills; the twin's
  // verdict, with its rules, is what SendDisturbance prints.
  int Run() const {
    if (joint_torque.empty() == ee_wrench.empty()) {
      throw std::invalid_argument("disturb: give one of --joint-torque or --ee-wrench");
    }
    if (steps.empty() == !now) throw std::invalid_argument("disturb: give one of --steps FROM:TO or --now");
    sim::CheckId(common.twin_id, "--twin");
    sim::DisturbanceRequest request;
    request.id = id.empty() ? "twinctl-" + std::to_string(::getpid()) : id;
    sim::CheckId(request.id, "--id");
    if (!joint_torque.empty()) {
      request.kind = sim::DisturbanceTarget::kJointTorque;
      request.values = ParseNumbers(joint_torque, 3, "--joint-torque");
    } else {
      request.kind = sim::DisturbanceTarget::kEndEffectorWrench;
      request.values = ParseNumbers(ee_wrench, 6, "--ee-wrench");
    }
    if (now) {
      if (!(duration > 0.0)) throw std::invalid_argument("disturb: --now needs --duration S > 0");
      request.now = true;
      request.duration = duration;
    } else {
      const auto colon = steps.find(':');
      if (colon == std::string::npos) throw std::invalid_argument("--steps: expected FROM:TO, got '" + steps + "'");
      try {
        std::size_t used = 0;
        const std::string from = steps.substr(0, colon), to = steps.substr(colon + 1);
        request.start_step = std::stoll(from, &used);
        if (used != from.size()) throw std::invalid_argument("");
        if (to.empty() || to == "end") {
          request.end_step = sim::kOpenEnded;
        } else {
          request.end_step = std::stoll(to, &used);
          if (used != to.size()) throw std::invalid_argument("");
        }
      } catch (const std::exception&) {
        throw std::invalid_argument("--steps: expected whole numbers FROM:TO, got '" + steps + "'");
      }
    }
    if (!shape.empty()) request.shape = util::ValueOf<sim::DisturbanceShape>(shape);
    request.frequency = frequency;
    request.phase = phase;
    request.seed = seed;
    request.hold_steps = static_cast<std::int64_t>(hold_steps);
    return SendDisturbance(common, ToDisturbanceMessage(common.twin_id, request));
  }
};

struct CancelCommand {
  Common common;
  std::string id;
  bool all = false;
  CLI::App* app = nullptr;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("cancel", "remove a disturbance (or all) from a twin");
    AddCommon(app, &common);
    app->add_option("--id", id, "the disturbance id")->excludes(app->add_flag("--all", all, "every disturbance published so far"));
  }
  int Run() const {
    if (id.empty() && !all) throw std::invalid_argument("cancel: give --id NAME or --all");
    sim::CheckId(common.twin_id, "--twin");
    msg::Disturbance d;
    d.twin_id(common.twin_id);
    d.disturbance_id(all ? "*" : id);
    sim::CheckId(d.disturbance_id().to_string(), "--id", true);
    d.cancel(true);
    return SendDisturbance(common, d);
  }
};

struct ReplayCommand {
  Common common;
  std::string torques, out, q0, qd0;
  long episode = -1;
  CLI::App* app = nullptr;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("replay", "drive a lockstep twin open loop (arm_sim's CSV formats)");
    AddCommon(app, &common);
    app->add_option("--torques", torques, "input CSV tau1,tau2,tau3, one row per period")->required();
    app->add_option("--out", out, "output CSV step,t,q1,q2,q3,qd1,qd2,qd3,x,y,z")->required();
    app->add_option("--q0", q0, "initial joint angles a,b,c in rad (default hanging 0,-pi/2,0)");
    app->add_option("--qd0", qd0, "initial joint rates a,b,c in rad/s");
    app->add_option("--episode", episode, "episode number to use (default: derived from the pid)");
  }
  int Run() const {
    sim::CheckId(common.twin_id, "--twin");
    return Replay(common, torques, out, q0, qd0, episode);
  }
};

struct WatchCommand {
  Common common;
  long count = 0;
  CLI::App* app = nullptr;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("watch", "print states, statuses and metrics as they arrive");
    AddCommon(app, &common, true);
    app->add_option("--count", count, "stop after this many lines (default: until Ctrl-C)");
  }
  int Run() const { return Watch(common, app->count("--twin") == 0, count); }
};

struct ListCommand {
  Common common;
  CLI::App* app = nullptr;

  void Add(CLI::App& parent) {
    common.timeout = 2.0;
    app = parent.add_subcommand("list", "list the twins that answer");
    app->add_option("--domain", common.domain, "DDS domain id")->capture_default_str();
    app->add_option("--timeout", common.timeout, "seconds to listen")->capture_default_str();
    AddSecurity(app, &common);
  }
  int Run() const { return List(common); }
};

struct WaitCommand {
  Common common;
  std::uint32_t disturbances = 0;
  CLI::App* app = nullptr;

  void Add(CLI::App& parent) {
    app = parent.add_subcommand("wait",
                                "wait until a twin answers (and holds at least N disturbances); print its status");
    AddCommon(app, &common);
    app->add_option("--disturbances", disturbances, "disturbances the twin must hold")->capture_default_str();
  }
  int Run() const {
    sim::CheckId(common.twin_id, "--twin");
    return Wait(common, disturbances);
  }
};

int Run(int argc, char** argv) {
  CLI::App app{"twinctl: command-line DDS client of armtwin's twins"};
  app.require_subcommand(1);
  DisturbCommand disturb;
  CancelCommand cancel;
  ReplayCommand replay;
  WatchCommand watch;
  ListCommand list;
  WaitCommand wait;
  disturb.Add(app);
  cancel.Add(app);
  replay.Add(app);
  watch.Add(app);
  list.Add(app);
  wait.Add(app);
  if (const auto code = ParseCommandLine(app, argc, argv)) return *code;
  spdlog::set_level(spdlog::level::warn);
  for (const auto& [sub, common] : {std::pair{disturb.app, &disturb.common}, {cancel.app, &cancel.common},
                                    {replay.app, &replay.common}, {watch.app, &watch.common},
                                    {list.app, &list.common}, {wait.app, &wait.common}}) {
    if (*sub) UseSecurity(*common);
  }
  if (*disturb.app) return disturb.Run();
  if (*cancel.app) return cancel.Run();
  if (*replay.app) return replay.Run();
  if (*wait.app) return wait.Run();
  if (*watch.app) return watch.Run();
  return list.Run();
}

}  // namespace
}  // namespace armtwin::services

int main(int argc, char** argv) {
  try {
    return armtwin::services::Run(argc, argv);
  } catch (const armtwin::services::TwinUnavailable& e) {
    std::cerr << "twinctl: " << e.what() << "\n";
    return 2;
  } catch (const armtwin::services::AccessDenied& e) {
    std::cerr << "twinctl: " << e.what() << "\n";
    return 4;
  } catch (const std::exception& e) {
    std::cerr << "twinctl: error: " << e.what() << "\n";
    return 1;
  }
}
