// flood_client: a hostile DDS client for the reliability tests and
// scripts/bench-flood.sh. It publishes invalid commands, resets and
// disturbances at one twin as fast as it is allowed (a bounded rate), each
// of which the twin must reject while it serves its legitimate clients:
//
//   flood_client --domain 84 --twin arm0 --rate 20000 --seconds 10
//
// Every sample is invalid, so a twin that does its job is unchanged by
// them: NaN or absurd torques and commands for episodes that are not the
// twin's, resets with a NaN or out-of-limit initial state, disturbances
// with NaN values or fields that do not apply, and cancels with junk in
// them. (A valid reset or cancel would change the twin: keeping those out
// is access control, not validation.) Prints one JSON line at the end:
// {"sent": N, "seconds": S, "rate": N/S}.

#include <chrono>
#include <cstdint>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "services/protocol/participant.h"
#include "services/protocol/twin_client.h"
#include "services/process.h"

namespace armtwin::services {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int Run(int argc, char** argv) {
  CLI::App app{"flood_client: publishes invalid input at a twin at a bounded rate"};
  int domain = 0;
  std::string twin = "arm0";
  double rate = 20000.0, seconds = 10.0;
  std::uint64_t seed = 1;
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--twin", twin, "the twin to flood")->capture_default_str();
  app.add_option("--rate", rate, "samples per second, all kinds together")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--seconds", seconds, "how long")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--seed", seed, "seed of the junk's generator")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  InstallStopSignals();
  Participant participant(domain, "flood_client");
  CommandWriter commands(participant);
  ResetWriter resets(participant);
  DisturbanceWriter disturbances(participant);
  // Flood only once the twin hears all three, so every sample counts.
  TwinStatuses statuses(participant, twin);
  if (!statuses.Await(Clock::now() + std::chrono::seconds(20), [&](const msg::ServiceStatus&) {
        const auto& w = statuses.last_writer();
        return w && commands.MatchedWithParticipantOf(*w) && resets.MatchedWithParticipantOf(*w) &&
               disturbances.MatchedWithParticipantOf(*w);
      })) {
    std::cerr << "flood_client: twin '" << twin << "' not found on domain " << domain << "\n";
    return 2;
  }

  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::uint32_t> episode(0, 999999);  // below the evaluation ids
  std::uniform_int_distribution<std::int64_t> step(0, 100000);
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  std::uint64_t sent = 0;
  while (!StopRequested().load()) {
    const auto now = Clock::now();
    if (now >= end) break;
    // Keep to the rate: the samples due by now, then a short sleep.
    const auto due = static_cast<std::uint64_t>(std::chrono::duration<double>(now - start).count() * rate);
    if (sent >= due) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    switch (sent % 6) {
      case 0: {
        msg::JointCommand c;
        c.twin_id(twin);
        c.episode(episode(rng));
        c.step(step(rng));
        c.torque({kNaN, 0.0, 1.0});
        commands.Write(c);
        break;
      }
      case 1: {
        msg::JointCommand c;
        c.twin_id(twin);
        c.episode(episode(rng));
        c.step(step(rng));
        c.torque({0.0, 1e9, 0.0});
        commands.Write(c);
        break;
      }
      case 2: {
        msg::EpisodeReset r;
        r.twin_id(twin);
        r.episode(episode(rng));
        r.q0({0.0, kNaN, 0.0});
        resets.Write(r);
        break;
      }
      case 3: {
        msg::EpisodeReset r;
        r.twin_id(twin);
        r.episode(episode(rng));
        r.q0({0.0, 0.0, 0.0});
        r.mode(static_cast<msg::TwinMode>(7));
        resets.Write(r);
        break;
      }
      case 4: {
        msg::Disturbance d;
        d.twin_id(twin);
        d.disturbance_id("flood-" + std::to_string(sent % 64));
        d.values({kNaN, 0, 0, 0, 0, 0});
        d.end_step(-1);
        disturbances.Write(d);
        break;
      }
      default: {
        msg::Disturbance d;
        d.twin_id(twin);
        d.disturbance_id("*");
        d.cancel(true);
        d.seed(rng() | 1);  // junk in a cancel: rejected, so nothing is removed
        disturbances.Write(d);
        break;
      }
    }
    ++sent;
  }
  const double took = std::chrono::duration<double>(Clock::now() - start).count();
  std::cout << "{\"sent\": " << sent << ", \"seconds\": " << took << ", \"rate\": " << static_cast<double>(sent) / took << "}"
            << std::endl;
  return 0;
}

}  // namespace
}  // namespace armtwin::services

int main(int argc, char** argv) {
  try {
    return armtwin::services::Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "flood_client: " << e.what() << "\n";
    return 1;
  }
}
