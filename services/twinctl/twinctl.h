#pragma once

/// @file
/// What twinctl's subcommands do, as a library its main.cc wires to the
/// command line: the options every subcommand shares, and one function per
/// subcommand returning its exit code (0 done; 1 bad input, or the twin
/// rejected it; 2 no twin answered, or it did not acknowledge; 3 `wait`'s
/// goal not reached; 4 refused by DDS Security, thrown as AccessDenied).

#include <chrono>
#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

#include "idl/armtwin.h"
#include "services/protocol/participant.h"
#include "services/protocol/security.h"

namespace armtwin::services {

/// Options shared by every subcommand.
struct Common {
  std::string twin_id = "arm0";
  int domain = 0;
  double timeout = 5.0;  // s
  std::string security;  // --security DIR, else ARMTWIN_SECURITY
  std::string role = "observer";
  bool verbose = false;  // --verbose: Fast DDS's own log lines too
  std::chrono::milliseconds Timeout() const {
    return std::chrono::milliseconds(static_cast<long>(timeout * 1000.0));
  }
};

/// --security, --role and --verbose.
void AddSecurity(CLI::App* sub, Common* c);
/// --twin, --domain, --timeout and AddSecurity's; `twin_optional`: --twin
/// narrows to one twin (default: all).
void AddCommon(CLI::App* sub, Common* c, bool twin_optional = false);
/// Joins the subcommand's participants with the security it names (none
/// without --security or ARMTWIN_SECURITY).
void UseSecurity(const Common& c);

/// One line of a status, a state, an episode's metrics.
std::string Describe(const msg::ServiceStatus& s);
std::string Describe(const msg::JointState& s);
std::string Describe(const msg::EpisodeMetrics& m);

/// The plain message for a twin that never answered, with what
/// `participant` heard instead (Participant::Silence); returns exit code 2.
int NoTwin(const Common& c, const Participant& participant);
/// disturb, cancel: publishes `d` and prints the twin's verdict
/// (DisturbancePublisher).
int SendDisturbance(const Common& c, const msg::Disturbance& d);
/// wait: until the twin answers and holds at least `disturbances`; prints
/// its status then.
int Wait(const Common& c, std::uint32_t disturbances);
/// replay: the torques of `torques_path` open loop on a lockstep twin, the
/// states to `out_path` (arm_sim's formats); q0, qd0 as "a,b,c" (empty:
/// hanging, at rest); `episode` < 0: one of the tools' range.
int Replay(const Common& c, const std::string& torques_path, const std::string& out_path,
           const std::string& q0_text, const std::string& qd0_text, long episode);
/// watch: statuses, states and metrics as they arrive, of one twin or all,
/// until `count` lines (0: until a signal).
int Watch(const Common& c, bool all_twins, long count);
/// list: the twins that answer within the timeout.
int List(const Common& c);

}  // namespace armtwin::services
