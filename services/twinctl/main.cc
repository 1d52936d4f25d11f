// twinctl: the command-line DDS client of armtwin's twins.
//   twinctl disturb --twin arm0 (--joint-torque a,b,c | --ee-wrench fx,fy,fz,tx,ty,tz)
//                   (--steps FROM:TO | --now --duration S) [--id NAME] [--shape ...] [--hold-steps N]
//   twinctl cancel  --twin arm0 (--id NAME | --all)
//   twinctl replay  --twin arm0 --torques IN.csv --out OUT.csv [--q0 a,b,c] [--qd0 a,b,c]
//   twinctl watch   [--twin arm0] [--count N] [--timeout S]
//   twinctl list    [--timeout S]
//   twinctl wait    --twin arm0 [--disturbances N] [--timeout S]
// Every subcommand takes --domain N and --timeout S, waits for its peers up
// to the timeout, and says plainly when no twin answers.
//
// Every subcommand also takes --security DIR (or ARMTWIN_SECURITY) and
// --role R: on a secured domain it joins as an observer, unless told
// --role injector (disturb, cancel) or --role agent (replay).
//
// Exit codes: 0 done; 1 bad input, or the twin rejected it; 2 no twin
// answered (or it did not acknowledge); 3 (wait) the twin answered but did
// not reach what was awaited within the timeout; 4 DDS Security refused it
// (the role may not publish what the subcommand publishes).

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdint>
#include <exception>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <spdlog/spdlog.h>

#include "services/cli_parse.h"
#include "services/dds/convert.h"
#include "services/dds/dds.h"
#include "services/dds/twin_client.h"
#include "sim/disturbance.h"
#include "sim/id.h"
#include "sim/replay.h"
#include "sim/twin_session.h"

namespace armtwin::services {
namespace {

namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

/// Options shared by every subcommand.
struct Common {
  std::string twin_id = "arm0";
  int domain = 0;
  double timeout = 5.0;  // s
  std::string security;  // --security DIR, else ARMTWIN_SECURITY
  std::string role = "observer";
  std::chrono::milliseconds Timeout() const {
    return std::chrono::milliseconds(static_cast<long>(timeout * 1000.0));
  }
};

void AddSecurity(CLI::App* sub, Common* c) {
  sub->add_option("--security", c->security,
                  "DDS Security directory (scripts/make-pki.sh; default $ARMTWIN_SECURITY)");
  sub->add_option("--role", c->role,
                  "with security: the role whose files to use (disturb and cancel need injector, replay agent)")
      ->check(CLI::IsMember({"observer", "injector", "agent", "twin"}))
      ->capture_default_str();
}

// Joins the subcommand's participants with the security it names (none
// without --security or ARMTWIN_SECURITY).
void UseSecurity(const Common& c) { SetProcessSecurity(SecurityFor(ParseRole(c.role, "--role"), c.security)); }

void AddCommon(CLI::App* sub, Common* c, bool twin_optional = false) {
  sub->add_option("--twin", c->twin_id, twin_optional ? "only this twin (default: all)" : "twin id")
      ->capture_default_str();
  sub->add_option("--domain", c->domain, "DDS domain id")->capture_default_str();
  sub->add_option("--timeout", c->timeout, "seconds to wait for the twin")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  AddSecurity(sub, c);
}

std::string Format(const std::array<double, 3>& a) {
  char text[96];
  std::snprintf(text, sizeof(text), "[%.6f, %.6f, %.6f]", a[0], a[1], a[2]);
  return text;
}

std::string Describe(const msg::ServiceStatus& s) {
  std::ostringstream out;
  out << "status  " << s.twin_id().to_string() << " " << s.service().to_string() << " "
      << ToString(s.health()) << " " << ToString(s.mode()) << " episode " << s.episode() << " step "
      << s.step() << " commands " << s.commands_accepted() << "/" << s.commands_rejected() << " rejected"
      << " resets " << s.resets_accepted() << "/" << s.resets_rejected() << " disturbances "
      << s.active_disturbances() << " active (" << s.disturbances_accepted() << " accepted, "
      << s.disturbances_rejected() << " rejected) missed " << s.missed_deadlines() << " stale "
      << s.stale_periods();
  if (!s.last_disturbance_id().to_string().empty()) {
    out << " last disturbance '" << s.last_disturbance_id().to_string() << "'";
  }
  if (!s.last_rejection().to_string().empty()) out << " | last rejection: " << s.last_rejection().to_string();
  return out.str();
}

std::string Describe(const msg::JointState& s) {
  std::ostringstream out;
  out << "state   " << s.twin_id().to_string() << " episode " << s.episode() << " step " << s.step()
      << " t " << s.t() << " q " << Format(s.q()) << " p_WE " << Format(s.p_WE()) << " disturbance "
      << Format(s.disturbance_torque()) << (s.limit_violated() ? " LIMIT" : "");
  return out.str();
}

std::string Describe(const msg::EpisodeMetrics& m) {
  std::ostringstream out;
  out << "metrics " << m.twin_id().to_string() << " stage " << m.stage() << " episode " << m.episode()
      << " steps " << m.steps() << " rmse " << m.position_rmse() * 1e3 << " mm return "
      << m.episode_return() << " wall " << m.wall_time() << " s";
  return out.str();
}

// The plain message for a twin that never answered; returns exit code 2.
int NoTwin(const Common& c) {
  std::cerr << "twinctl: no twin '" << c.twin_id << "' answered on DDS domain " << c.domain << " within "
            << c.timeout << " s\n";
  return 2;
}

// Publishes one disturbance (or cancellation) and waits for the twin to
// acknowledge it in its status. Returns the exit code.
int SendDisturbance(const Common& c, const msg::Disturbance& d) {
  Participant participant(c.domain, "twinctl");
  std::optional<DisturbanceWriter> made;
  try {
    made.emplace(participant);
  } catch (const AccessDenied& e) {
    throw AccessDenied(std::string(e.what()) + "; disturb and cancel need --role injector");
  }
  DisturbanceWriter& writer = *made;
  TwinStatuses twin(participant, c.twin_id);
  const std::string id = d.disturbance_id().to_string();
  const auto deadline = Clock::now() + c.Timeout();
  // The twin's own disturbance reader, not some other twin's: the
  // acknowledgement below is awaited from this twin.
  const auto matched = [&](const msg::ServiceStatus&) {
    return twin.last_writer() && writer.MatchedWithParticipantOf(*twin.last_writer());
  };
  if (!twin.Await(deadline, matched)) {
    if (!twin.last()) return NoTwin(c);
    std::cerr << "twinctl: twin '" << c.twin_id << "' on DDS domain " << c.domain
              << " answered, but its disturbance reader did not match within " << c.timeout << " s\n";
    return 2;
  }
  const msg::ServiceStatus before = *twin.last();
  writer.Write(d);
  const auto acknowledged = [&](const msg::ServiceStatus& s) {
    return s.last_disturbance_id().to_string() == id &&
           (s.disturbances_rejected() > before.disturbances_rejected() ||
            s.disturbances_accepted() > before.disturbances_accepted());
  };
  if (!twin.Await(deadline + c.Timeout(), acknowledged)) {
    std::cerr << "twinctl: twin '" << c.twin_id << "' did not acknowledge '" << id << "'\n";
    return 2;
  }
  const msg::ServiceStatus& s = *twin.last();
  if (s.disturbances_rejected() > before.disturbances_rejected()) {
    std::cerr << "twinctl: twin '" << c.twin_id << "' rejected it: " << s.last_rejection().to_string() << "\n";
    return 1;
  }
  std::cout << (d.cancel() ? "cancelled '" : "twin '" + c.twin_id + "' accepted disturbance '") << id << "' ("
            << s.active_disturbances() << " active)\n";
  return 0;
}

// Waits until the twin answers and holds at least `disturbances`
// disturbances; prints its status then. Returns the exit code.
int Wait(const Common& c, std::uint32_t disturbances) {
  Participant participant(c.domain, "twinctl");
  TwinStatuses twin(participant, c.twin_id);
  const bool held = twin.Await(Clock::now() + c.Timeout(), [&](const msg::ServiceStatus& s) {
    return s.active_disturbances() >= disturbances;
  });
  if (held) {
    std::cout << Describe(*twin.last()) << "\n";
    return 0;
  }
  if (!twin.last()) return NoTwin(c);
  std::cerr << "twinctl: twin '" << c.twin_id << "' on DDS domain " << c.domain << " holds "
            << twin.last()->active_disturbances() << " disturbance(s), not the " << disturbances
            << " awaited, after " << c.timeout << " s\n";
  return 3;
}

int Replay(const Common& c, const std::string& torques_path, const std::string& out_path,
           const std::string& q0_text, const std::string& qd0_text, long episode) {
  const std::vector<sim::Vector3> torques = sim::ReadTorqueCsv(torques_path);
  const sim::Vector3 q0 = ParseVector3(q0_text, "--q0", sim::HangingPose());
  const sim::Vector3 qd0 = ParseVector3(qd0_text, "--qd0", sim::Vector3::Zero());
  Participant participant(c.domain, "twinctl");
  std::optional<TwinClient> made;
  try {
    made.emplace(participant, c.twin_id, c.Timeout());
  } catch (const AccessDenied& e) {
    throw AccessDenied(std::string(e.what()) + "; replay needs --role agent");
  }
  TwinClient& client = *made;
  client.WaitForTwin();
  msg::EpisodeReset reset;
  // Without --episode: an id of the tools' range, apart from training's.
  const std::uint32_t own = sim::kEvaluationEpisodeBase + static_cast<std::uint32_t>(::getpid()) % sim::kEvaluationEpisodeBase;
  reset.episode(episode >= 0 ? static_cast<std::uint32_t>(episode) : own);
  reset.q0(ToArray(q0));
  reset.qd0(ToArray(qd0));
  reset.mode(msg::TWIN_MODE_LOCKSTEP);
  std::vector<sim::TwinState> states;
  states.reserve(torques.size() + 1);
  states.push_back(FromStateMessage(client.Reset(reset)));
  for (const sim::Vector3& tau : torques) states.push_back(FromStateMessage(client.Step(tau)));
  sim::WriteStateCsv(out_path, states);
  std::cout << "twinctl: replayed " << torques.size() << " periods on twin '" << c.twin_id << "' -> "
            << out_path << "\n";
  return 0;
}

int Watch(const Common& c, bool all_twins, long count) {
  Participant participant(c.domain, "twinctl");
  StateReader states(participant);
  StatusReader statuses(participant);
  MetricsReader metrics(participant);
  dds::WaitSet waitset;
  waitset.attach_condition(states.condition());
  waitset.attach_condition(statuses.condition());
  waitset.attach_condition(metrics.condition());
  InstallStopSignals();
  long printed = 0;
  auto mine = [&](const auto& id) { return all_twins || id.to_string() == c.twin_id; };
  const auto deadline = Clock::now() + c.Timeout();
  dds::ConditionSeq active;
  while (!StopRequested().load() && (count <= 0 || printed < count)) {
    waitset.wait(active, ToDuration(std::chrono::milliseconds(100)));
    msg::JointState state;
    msg::ServiceStatus status;
    msg::EpisodeMetrics metric;
    while ((count <= 0 || printed < count) && statuses.Take(&status)) {
      if (mine(status.twin_id())) std::cout << Describe(status) << "\n", ++printed;
    }
    while ((count <= 0 || printed < count) && states.Take(&state)) {
      if (mine(state.twin_id())) std::cout << Describe(state) << "\n", ++printed;
    }
    while ((count <= 0 || printed < count) && metrics.Take(&metric)) {
      if (mine(metric.twin_id())) std::cout << Describe(metric) << "\n", ++printed;
    }
    std::cout.flush();
    if (printed == 0 && Clock::now() > deadline) {
      std::cerr << "twinctl: nothing heard from " << (all_twins ? "any twin" : "twin '" + c.twin_id + "'")
                << " on DDS domain " << c.domain << " within " << c.timeout << " s\n";
      return 2;
    }
  }
  return 0;
}

int List(const Common& c) {
  Participant participant(c.domain, "twinctl");
  StatusReader statuses(participant);
  std::map<std::string, msg::ServiceStatus> twins;
  const auto deadline = Clock::now() + c.Timeout();
  msg::ServiceStatus s;
  while (Clock::now() < deadline) {
    while (statuses.Take(&s)) {
      if (s.service().to_string() == kTwinServiceName) twins[s.twin_id().to_string()] = s;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (twins.empty()) {
    std::cerr << "twinctl: no twins found on DDS domain " << c.domain << " within " << c.timeout << " s\n";
    return 2;
  }
  std::printf("%-20s %-9s %-9s %10s %10s %8s\n", "twin", "mode", "health", "episode", "step", "active");
  for (const auto& [id, st] : twins) {
    std::printf("%-20s %-9s %-9s %10u %10lld %8u\n", id.c_str(), ToString(st.mode()).c_str(),
                ToString(st.health()).c_str(), st.episode(), static_cast<long long>(st.step()),
                st.active_disturbances());
  }
  return 0;
}

int Run(int argc, char** argv) {
  CLI::App app{"twinctl: command-line DDS client of armtwin's twins"};
  app.require_subcommand(1);

  Common disturb_common;
  std::string joint_torque, ee_wrench, steps, id, shape;
  bool now = false;
  double duration = 0.0, frequency = 0.0, phase = 0.0;
  std::uint64_t seed = 0, hold_steps = 0;
  CLI::App* disturb = app.add_subcommand("disturb", "apply a disturbance to a twin");
  AddCommon(disturb, &disturb_common);
  auto* jt = disturb->add_option("--joint-torque", joint_torque, "joint torques a,b,c in N*m");
  auto* ew = disturb->add_option("--ee-wrench", ee_wrench, "end-effector wrench fx,fy,fz,tx,ty,tz (N, N*m, world)");
  jt->excludes(ew);
  auto* st = disturb->add_option("--steps", steps, "window FROM:TO of control steps ([FROM, TO), TO empty: to the end)");
  auto* nw = disturb->add_flag("--now", now, "start at the twin's current step");
  disturb->add_option("--duration", duration, "with --now: seconds the disturbance lasts");
  st->excludes(nw);
  disturb->add_option("--id", id, "disturbance id (default twinctl-<pid>), to cancel or replace it");
  disturb->add_option("--shape", shape,
                      "constant, impulse, sine, random or random_hold (default: impulse for a bounded window)")
      ->check(CLI::IsMember({"constant", "impulse", "sine", "random", "random_hold"}));
  disturb->add_option("--frequency", frequency, "sine frequency in Hz");
  disturb->add_option("--phase", phase, "sine phase in rad");
  disturb->add_option("--seed", seed, "random generator seed");
  disturb->add_option("--hold-steps", hold_steps, "random_hold: control steps each random value is held");

  Common cancel_common;
  std::string cancel_id;
  bool cancel_all = false;
  CLI::App* cancel = app.add_subcommand("cancel", "remove a disturbance (or all) from a twin");
  AddCommon(cancel, &cancel_common);
  auto* ci = cancel->add_option("--id", cancel_id, "the disturbance id");
  auto* ca = cancel->add_flag("--all", cancel_all, "every disturbance published so far");
  ci->excludes(ca);

  Common replay_common;
  std::string torques_path, out_path, q0, qd0;
  long episode = -1;
  CLI::App* replay = app.add_subcommand("replay", "drive a lockstep twin open loop (arm_sim's CSV formats)");
  AddCommon(replay, &replay_common);
  replay->add_option("--torques", torques_path, "input CSV tau1,tau2,tau3, one row per period")->required();
  replay->add_option("--out", out_path, "output CSV step,t,q1,q2,q3,qd1,qd2,qd3,x,y,z")->required();
  replay->add_option("--q0", q0, "initial joint angles a,b,c in rad (default hanging 0,-pi/2,0)");
  replay->add_option("--qd0", qd0, "initial joint rates a,b,c in rad/s");
  replay->add_option("--episode", episode, "episode number to use (default: derived from the pid)");

  Common watch_common;
  long count = 0;
  CLI::App* watch = app.add_subcommand("watch", "print states, statuses and metrics as they arrive");
  AddCommon(watch, &watch_common, true);
  watch->add_option("--count", count, "stop after this many lines (default: until Ctrl-C)");

  Common list_common;
  list_common.timeout = 2.0;
  CLI::App* list = app.add_subcommand("list", "list the twins that answer");
  list->add_option("--domain", list_common.domain, "DDS domain id")->capture_default_str();
  list->add_option("--timeout", list_common.timeout, "seconds to listen")->capture_default_str();
  AddSecurity(list, &list_common);

  Common wait_common;
  std::uint32_t wait_disturbances = 0;
  CLI::App* wait = app.add_subcommand(
      "wait", "wait until a twin answers (and holds at least N disturbances); print its status");
  AddCommon(wait, &wait_common);
  wait->add_option("--disturbances", wait_disturbances, "disturbances the twin must hold")->capture_default_str();

  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);
  for (const auto& [sub, common] : {std::pair{disturb, &disturb_common}, {cancel, &cancel_common},
                                    {replay, &replay_common}, {watch, &watch_common}, {list, &list_common},
                                    {wait, &wait_common}}) {
    if (*sub) UseSecurity(*common);
  }

  if (*disturb) {
    if (joint_torque.empty() == ee_wrench.empty()) {
      throw std::invalid_argument("disturb: give one of --joint-torque or --ee-wrench");
    }
    if (steps.empty() == !now) throw std::invalid_argument("disturb: give one of --steps FROM:TO or --now");
    sim::CheckId(disturb_common.twin_id, "--twin");
    msg::Disturbance d;
    d.twin_id(disturb_common.twin_id);
    d.disturbance_id(id.empty() ? "twinctl-" + std::to_string(::getpid()) : id);
    sim::CheckId(d.disturbance_id().to_string(), "--id");
    std::array<double, 6> values{};
    if (!joint_torque.empty()) {
      const auto v = ParseNumbers(joint_torque, 3, "--joint-torque");
      std::copy(v.begin(), v.end(), values.begin());
      d.kind(msg::DISTURBANCE_JOINT_TORQUE);
    } else {
      const auto v = ParseNumbers(ee_wrench, 6, "--ee-wrench");
      std::copy(v.begin(), v.end(), values.begin());
      d.kind(msg::DISTURBANCE_EE_WRENCH);
    }
    d.values(values);
    bool bounded = true;
    if (now) {
      if (!(duration > 0.0)) throw std::invalid_argument("disturb: --now needs --duration S > 0");
      d.now(true);
      d.duration(duration);
    } else {
      const auto colon = steps.find(':');
      if (colon == std::string::npos) throw std::invalid_argument("--steps: expected FROM:TO, got '" + steps + "'");
      try {
        std::size_t used = 0;
        const std::string from = steps.substr(0, colon), to = steps.substr(colon + 1);
        d.start_step(std::stoll(from, &used));
        if (used != from.size()) throw std::invalid_argument("");
        if (to.empty() || to == "end") {
          d.end_step(sim::kOpenEnded);
          bounded = false;
        } else {
          d.end_step(std::stoll(to, &used));
          if (used != to.size()) throw std::invalid_argument("");
        }
      } catch (const std::exception&) {
        throw std::invalid_argument("--steps: expected whole numbers FROM:TO, got '" + steps + "'");
      }
    }
    const sim::DisturbanceShape s =
        shape.empty() ? (bounded ? sim::DisturbanceShape::kImpulse : sim::DisturbanceShape::kConstant)
                      : sim::ParseDisturbanceShape(shape);
    d.shape(ToShapeMessage(s));
    d.frequency(frequency);
    d.phase(phase);
    d.seed(seed);
    d.hold_steps(hold_steps);
    return SendDisturbance(disturb_common, d);
  }
  if (*cancel) {
    if (cancel_id.empty() && !cancel_all) throw std::invalid_argument("cancel: give --id NAME or --all");
    sim::CheckId(cancel_common.twin_id, "--twin");
    msg::Disturbance d;
    d.twin_id(cancel_common.twin_id);
    d.disturbance_id(cancel_all ? "*" : cancel_id);
    sim::CheckId(d.disturbance_id().to_string(), "--id", true);
    d.cancel(true);
    return SendDisturbance(cancel_common, d);
  }
  if (*replay) {
    sim::CheckId(replay_common.twin_id, "--twin");
    return Replay(replay_common, torques_path, out_path, q0, qd0, episode);
  }
  if (*wait) {
    sim::CheckId(wait_common.twin_id, "--twin");
    return Wait(wait_common, wait_disturbances);
  }
  if (*watch) {
    const bool all = watch->count("--twin") == 0;
    return Watch(watch_common, all, count);
  }
  return List(list_common);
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
