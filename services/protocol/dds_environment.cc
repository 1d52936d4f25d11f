#include "services/protocol/dds_environment.h"

#include <algorithm>
#include <limits>
#include <thread>

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include "services/protocol/convert.h"
#include "services/protocol/disturbance_publisher.h"
#include "util/text.h"

namespace armtwin::services {

DdsEnvironment::DdsEnvironment(Participant& participant, const std::string& twin_id,
                               std::chrono::milliseconds timeout, double control_period)
    : participant_(participant),
      client_(participant, twin_id, timeout),
      statuses_(participant, twin_id),
      timeout_(timeout),
      requested_period_(control_period),
      period_(control_period > 0.0 ? control_period : sim::TwinConfig{}.control_period) {
  client_.WaitForTwin();
  // The counters later waits compare against: the twin's latest status
  // (transient-local, so it comes as soon as this reader matches).
  if (!statuses_.Await(std::chrono::steady_clock::now() + timeout_, [](const msg::ServiceStatus&) { return true; })) {
    throw TwinUnavailable("twin '" + twin_id + "' answered, but its status did not reach this reader within " +
                          std::to_string(timeout_.count()) + " ms");
  }
}

sim::TwinState DdsEnvironment::Reset(const agent::EpisodeStart& start) {
  msg::EpisodeReset reset;
  reset.episode(start.episode);
  reset.q0(ToArray(start.q0));
  reset.qd0(ToArray(start.qd0));
  reset.mode(msg::TWIN_MODE_LOCKSTEP);
  reset.control_period(start.control_period > 0.0 ? start.control_period : requested_period_);
  reset.undisturbed(start.undisturbed);
  for (const std::string& id : start.undisturbed_except) reset.undisturbed_except().emplace_back(id);
  if (start.model_options) {
    reset.use_model_options(true);
    reset.mass_scale(ToArray(start.model_options->mass_scale));
    reset.viscous_friction(ToArray(start.model_options->viscous_friction));
  }
  if (start.command_delay) {
    reset.use_command_delay(true);
    reset.command_delay(*start.command_delay);
  }
  return FromStateMessage(client_.Reset(reset));
}

void DdsEnvironment::Send(const sim::Vector3& torque) {
  if (agent_delay_.count() > 0) std::this_thread::sleep_for(agent_delay_);
  client_.Send(torque);
}

sim::TwinState DdsEnvironment::Receive() { return FromStateMessage(client_.Receive()); }

std::string DdsEnvironment::Describe() const {
  return std::string(client_.realtime() ? "realtime " : "") + "DDS twin '" + client_.twin_id() + "' on domain " + std::to_string(participant_.domain());
}

ReferenceWriter* DdsEnvironment::reference_writer() {
  if (!references_ && !references_refused_) {
    try {
      references_ = std::make_unique<ReferenceWriter>(participant_);
    } catch (const AccessDenied& e) {
      // Security files made before the topic existed: the path is for
      // viewers only, so the run goes on without it.
      spdlog::warn("{}; the episodes' paths are not published (make the files again with scripts/make-pki.sh)",
                   e.what());
      references_refused_ = true;
    }
  }
  return references_.get();
}

void DdsEnvironment::AnnouncePath(std::uint32_t episode, const sim::Trajectory& trajectory) {
  if (reference_writer() == nullptr) return;
  msg::TrackingReference reference;
  reference.twin_id(client_.twin_id());
  reference.episode(episode);
  reference.trajectory(trajectory.name().substr(0, 64));
  const std::size_t n = std::min(trajectory.points().size(), kMaxReferencePoints);
  std::vector<double>& p = reference.p_desired();
  p.reserve(3 * n);
  for (std::size_t k = 0; k < n; ++k) {
    const sim::Vector3& point = trajectory.points()[k].p_WE;
    p.insert(p.end(), {point(0), point(1), point(2)});
  }
  if (ReferenceWriter* writer = reference_writer()) writer->Write(reference);
}

DisturbanceWriter& DdsEnvironment::disturbance_writer() {
  if (!disturbances_) {
    disturbances_ = std::make_unique<DisturbanceWriter>(participant_);
  }
  return *disturbances_;
}

namespace {

std::vector<std::string> Ids(const std::vector<sim::NamedDisturbance>& scenario) {
  std::vector<std::string> ids;
  for (const auto& d : scenario) ids.push_back(d.id);
  return ids;
}

}  // namespace

void DdsEnvironment::HoldDisturbances(const std::vector<sim::NamedDisturbance>& scenario) {
  if (scenario.empty()) return;
  held_before_[Ids(scenario)] = held_disturbances();
  std::vector<msg::Disturbance> messages;
  for (const auto& d : scenario) messages.push_back(ToDisturbanceMessage(client_.twin_id(), d.id, d.profile));
  DisturbancePublisher publisher(disturbance_writer(), statuses_);
  const DisturbanceVerdict verdict = publisher.Publish(messages, std::chrono::steady_clock::now() + timeout_);
  switch (verdict.outcome) {
    case DisturbanceVerdict::Outcome::kAccepted: return;
    case DisturbanceVerdict::Outcome::kRejected:
      throw std::invalid_argument("twin '" + client_.twin_id() + "' rejected the scenario: " + verdict.reason);
    case DisturbanceVerdict::Outcome::kNoAnswer:
      throw TwinUnavailable("the twin did not acknowledge the scenario's disturbances (" + verdict.reason + ")");
  }
}

void DdsEnvironment::ReleaseDisturbances(const std::vector<sim::NamedDisturbance>& scenario) {
  if (scenario.empty()) return;
  // What the twin holds now, less these: more than before HoldDisturbances
  // when someone held another in the meantime (twinctl disturb --now, which
  // lasts until the episode ends).
  const auto before_it = held_before_.find(Ids(scenario));
  const std::size_t before = before_it == held_before_.end() ? 0 : before_it->second;
  if (before_it != held_before_.end()) held_before_.erase(before_it);
  const std::size_t held = held_disturbances();
  const std::size_t after = held > scenario.size() ? std::max(before, held - scenario.size()) : before;
  for (const auto& d : scenario) {
    msg::Disturbance cancel;
    cancel.twin_id(client_.twin_id());
    cancel.disturbance_id(d.id);
    cancel.cancel(true);
    disturbance_writer().Write(cancel);
  }
  const auto done = [after](const msg::ServiceStatus& s) { return s.active_disturbances() <= after; };
  if (statuses_.Await(std::chrono::steady_clock::now() + timeout_, done)) return;
  throw TwinUnavailable(fmt::format("withdrawing the scenario: the twin holds {} disturbance(s) after {} s, expected "
                                    "at most {}", held_disturbances(), std::chrono::duration<double>(timeout_).count(),
                                    after));
}

void DdsEnvironment::AwaitHeldDisturbances(std::size_t count, bool at_least, const std::string& why) {
  const auto done = [count, at_least](const msg::ServiceStatus& s) {
    return at_least ? s.active_disturbances() >= count : s.active_disturbances() == count;
  };
  if (statuses_.Await(std::chrono::steady_clock::now() + timeout_, done)) return;
  throw TwinUnavailable(fmt::format("{}: the twin holds {} disturbance(s) after {} s, expected {}{}", why,
                                    held_disturbances(),
                                    std::chrono::duration<double>(timeout_).count(), at_least ? "at least " : "",
                                    count));
}

std::size_t DdsEnvironment::held_disturbances() {
  // Everything the twin has said so far, so that a count taken now is not
  // an old one.
  statuses_.Drain();
  return statuses_.last()->active_disturbances();
}

std::vector<agent::HeldLoad> DdsEnvironment::LoadsHeld(bool this_episode) {
  std::vector<agent::HeldLoad> loads;
  // Now: the status reader that saw the last hold or release take effect
  // (the client's own may lag it by a sample). The episode's: the client's,
  // which takes every status as the episode runs.
  std::vector<msg::HeldDisturbance> held;
  if (this_episode) {
    held = client_.HeldThisEpisode();
  } else {
    statuses_.Drain();
    if (statuses_.last()) held = statuses_.last()->held_disturbances();
  }
  for (const msg::HeldDisturbance& h : held) {
    agent::HeldLoad load;
    load.id = h.profile().disturbance_id().to_string();
    try {
      // A held profile has its window placed (never `now`), and its values
      // were checked when the twin took it: no bound to check again.
      load.profile = ToProfile(h.profile(), 0, control_period(), std::numeric_limits<double>::infinity());
    } catch (const std::invalid_argument&) {
      continue;  // a listing this client cannot read (another twin's build)
    }
    load.publisher = util::Printable(h.publisher().to_string(), 64);
    loads.push_back(load);
  }
  return loads;
}

void DdsEnvironment::Reconnect(std::chrono::steady_clock::time_point deadline) {
  statuses_.Drain();
  const std::size_t held = statuses_.last() ? statuses_.last()->active_disturbances() : 0;
  client_.WaitForTwin(deadline);
  const auto& twin = client_.twin();
  const auto from_twin_holding = [&](const msg::ServiceStatus& s) {
    const auto& writer = statuses_.last_writer();
    return writer && SameParticipant(*writer, *twin) && s.active_disturbances() == held;
  };
  if (statuses_.Await(deadline, from_twin_holding)) return;
  throw TwinUnavailable(fmt::format("twin '{}' answered again but holds {} disturbance(s), not the {} it held before",
                                    client_.twin_id(), statuses_.last()->active_disturbances(), held));
}

}  // namespace armtwin::services
