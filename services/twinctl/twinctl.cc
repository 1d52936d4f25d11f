#include "services/twinctl/twinctl.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>
#include <vector>

#include <fastdds/dds/core/condition/WaitSet.hpp>

#include "services/cli_parse.h"
#include "services/protocol/convert.h"
#include "services/protocol/disturbance_publisher.h"
#include "services/protocol/twin_client.h"
#include "services/process.h"
#include "sim/id.h"
#include "sim/replay.h"
#include "sim/twin_session.h"
#include "util/text.h"

namespace armtwin::services {
namespace {

namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

std::string Format(const std::array<double, 3>& a) {
  char text[96];
  std::snprintf(text, sizeof(text), "[%.6f, %.6f, %.6f]", a[0], a[1], a[2]);
  return text;
}

}  // namespace

void AddSecurity(CLI::App* sub, Common* c) {
  sub->add_option("--security", c->security,
                  "DDS Security directory (scripts/make-pki.sh; default $ARMTWIN_SECURITY)");
  sub->add_option("--role", c->role,
                  "with security: the role whose files to use (disturb and cancel need injector, replay agent)")
      ->check(CLI::IsMember({"observer", "injector", "agent", "twin"}))
      ->capture_default_str();
  sub->add_flag("--verbose", c->verbose,
                "print Fast DDS's own log lines too (its SECURITY errors before a refusal, say)");
}

// Joins the subcommand's participants with the security it names (none
// without --security or ARMTWIN_SECURITY).
void UseSecurity(const Common& c) {
  ShowFastDdsLog(c.verbose);
  SetProcessSecurity(SecurityFor(ParseRole(c.role, "--role"), c.security));
}

void AddCommon(CLI::App* sub, Common* c, bool twin_optional) {
  auto* twin = sub->add_option("--twin", c->twin_id, twin_optional ? "only this twin (default: every twin)" : "twin id");
  if (!twin_optional) twin->capture_default_str();
  sub->add_option("--domain", c->domain, "DDS domain id")->capture_default_str();
  sub->add_option("--timeout", c->timeout, "seconds to wait for the twin")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  AddSecurity(sub, c);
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
    out << " last disturbance '" << util::Printable(s.last_disturbance_id().to_string(), 80) << "'";
  }
  if (!s.last_rejection().to_string().empty()) out << " | last rejection: " << util::Printable(s.last_rejection().to_string(), 500);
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
int NoTwin(const Common& c, const Participant& participant) {
  std::cerr << "twinctl: no twin '" << c.twin_id << "' answered on DDS domain " << c.domain << " within "
            << c.timeout << " s" << participant.Silence() << "\n";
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
  TwinStatuses twin(participant, c.twin_id);
  DisturbancePublisher publisher(*made, twin);
  const std::string id = d.disturbance_id().to_string();
  const auto deadline = Clock::now() + c.Timeout();
  if (!publisher.AwaitTwin(deadline)) {
    if (!publisher.statuses().last()) return NoTwin(c, participant);
    std::cerr << "twinctl: twin '" << c.twin_id << "' on DDS domain " << c.domain
              << " answered, but its disturbance reader did not match within " << c.timeout << " s\n";
    return 2;
  }
  if (d.cancel() && id != "*") {
    // Its status lists what it holds (all of it up to 16): a cancel of
    // an id it does not hold would change nothing, and is not sent.
    const msg::ServiceStatus& status = *publisher.statuses().last();
    const auto& held = status.held_disturbances();
    const bool listed_all = status.active_disturbances() <= held.size();
    const bool holds = std::any_of(held.begin(), held.end(), [&](const msg::HeldDisturbance& h) {
      return h.profile().disturbance_id().to_string() == id;
    });
    if (listed_all && !holds) {
      std::string ids;
      for (const msg::HeldDisturbance& h : held) {
        ids += (ids.empty() ? ": '" : "', '") + util::Printable(h.profile().disturbance_id().to_string(), 64);
      }
      std::cerr << "twinctl: twin '" << c.twin_id << "' holds no disturbance '" << util::Printable(id, 64)
                << "'; nothing was cancelled (it holds " << status.active_disturbances()
                << (ids.empty() ? "" : ids + "'") << ")\n";
      return 3;
    }
  }
  const DisturbanceVerdict verdict = publisher.Publish({d}, deadline + c.Timeout());
  switch (verdict.outcome) {
    case DisturbanceVerdict::Outcome::kNoAnswer:
      std::cerr << "twinctl: twin '" << c.twin_id << "' did not acknowledge '" << id << "'\n";
      return 2;
    case DisturbanceVerdict::Outcome::kRejected:
      std::cerr << "twinctl: twin '" << c.twin_id << "' rejected it: " << verdict.reason << "\n";
      return 1;
    case DisturbanceVerdict::Outcome::kAccepted: break;
  }
  std::cout << (d.cancel() ? "cancelled '" : "twin '" + c.twin_id + "' accepted disturbance '") << id << "' ("
            << verdict.status->active_disturbances() << " active)\n";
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
  if (!twin.last()) return NoTwin(c, participant);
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
                << " on DDS domain " << c.domain << " within " << c.timeout << " s" << participant.Silence() << "\n";
      return 2;
    }
  }
  return 0;
}

int List(const Common& c) {
  Participant participant(c.domain, "twinctl");
  StatusReader statuses(participant);
  std::map<std::string, msg::ServiceStatus> twins;
  // The participants answering as each twin: more than one is a conflict.
  std::map<std::string, std::vector<dds::InstanceHandle_t>> writers;
  const auto deadline = Clock::now() + c.Timeout();
  msg::ServiceStatus s;
  dds::SampleInfo info;
  while (Clock::now() < deadline) {
    while (statuses.Take(&s, &info)) {
      if (s.service().to_string() != kTwinServiceName) continue;
      const std::string id = s.twin_id().to_string();
      twins[id] = s;
      auto& seen = writers[id];
      if (std::none_of(seen.begin(), seen.end(),
                       [&](const dds::InstanceHandle_t& h) { return SameParticipant(h, info.publication_handle); })) {
        seen.push_back(info.publication_handle);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (twins.empty()) {
    std::cerr << "twinctl: no twins found on DDS domain " << c.domain << " within " << c.timeout << " s"
              << participant.Silence() << "\n";
    return 2;
  }
  std::printf("%-20s %-9s %-9s %10s %10s %8s\n", "twin", "mode", "health", "episode", "step", "active");
  for (const auto& [id, st] : twins) {
    std::printf("%-20s %-9s %-9s %10u %10lld %8u\n", id.c_str(), ToString(st.mode()).c_str(),
                ToString(st.health()).c_str(), st.episode(), static_cast<long long>(st.step()),
                st.active_disturbances());
  }
  for (const auto& [id, seen] : writers) {
    if (seen.size() > 1) {
      std::cerr << "twinctl: " << seen.size() << " twin_services answer as twin '" << util::Printable(id, 64)
                << "' on DDS domain " << c.domain << ": no client can tell them apart; stop all but one\n";
    }
  }
  return 0;
}

}  // namespace armtwin::services
