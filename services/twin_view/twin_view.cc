#include "services/twin_view/twin_view.h"

#include <stdexcept>

#include <spdlog/spdlog.h>
#include <thread>

#include <fastdds/dds/core/condition/WaitSet.hpp>

#include "services/protocol/convert.h"
#include "sim/arm_kinematics.h"
#include "sim/disturbance.h"
#include "sim/id.h"
#include "util/schema_json.h"
#include "util/text.h"

namespace armtwin::services {
namespace {

namespace dds = eprosima::fastdds::dds;
using nlohmann::json;
using Clock = std::chrono::steady_clock;


std::string ShapeName(msg::DisturbanceShape shape) {
  const std::optional<sim::DisturbanceShape> known = FromShapeMessage(shape);
  return known ? util::NameOf(*known) : "unknown";
}

json Array(const std::array<double, 3>& a) { return json::array({a[0], a[1], a[2]}); }

// A field of the page's JSON: present and of the type asked, else a
// refusal naming it.
template <typename T>
T Field(const json& body, const char* name) {
  if (!body.is_object() || !body.contains(name)) throw std::invalid_argument(std::string(name) + ": missing");
  try {
    return body.at(name).get<T>();
  } catch (const json::exception&) {
    throw std::invalid_argument(std::string(name) + ": not the right type (" + body.at(name).dump() + ")");
  }
}

}  // namespace

TwinView::TwinView(const TwinViewOptions& options)
    : options_(options),
      observer_(options.domain, "twin_view", ProcessSecurity()),
      statuses_(observer_),
      states_(observer_),
      metrics_(observer_),
      disturbances_(observer_),
      references_(observer_),
      writer_(observer_) {}

void TwinView::Run(const std::atomic<bool>& stop) {
  dds::WaitSet waitset;
  waitset.attach_condition(statuses_.condition());
  waitset.attach_condition(states_.condition());
  waitset.attach_condition(metrics_.condition());
  waitset.attach_condition(disturbances_.condition());
  waitset.attach_condition(references_.condition());
  dds::ConditionSeq active;
  while (!stop.load()) {
    waitset.wait(active, ToDuration(std::chrono::milliseconds(100)));
    Take();
  }
}

namespace {

// A sample from DDS names its twin (and a disturbance its own id) with a
// valid id or is dropped here: every page and every log shows these names,
// and a name may be any bytes a foreign writer put in it.
bool Named(const std::string& twin, const char* topic, std::uint64_t* dropped) {
  if (sim::IsValidId(twin)) return true;
  if ((*dropped)++ % 1000 == 0) {
    spdlog::warn("dropped a {} sample for twin '{}': not a valid id ({} such so far)", topic,
                 util::Printable(twin, 80), *dropped);
  }
  return false;
}

}  // namespace

void TwinView::Take() {
  msg::ServiceStatus status;
  while (statuses_.Take(&status)) {
    if (status.service().to_string() != kTwinServiceName) continue;
    if (!Named(status.twin_id().to_string(), "status", &dropped_)) continue;
    // Its free text is shown as it can be (a foreign twin may write anything).
    status.last_rejection(util::Printable(status.last_rejection().to_string(), 500));
    status.last_disturbance_id(util::Printable(status.last_disturbance_id().to_string(), 80));
    std::lock_guard<std::mutex> lock(mutex_);
    Twin& twin = twins_[status.twin_id().to_string()];
    twin.status = status;
    twin.status_time = Clock::now();
    status_arrived_.notify_all();
  }
  msg::JointState state;
  while (states_.Take(&state)) {
    if (!Named(state.twin_id().to_string(), "state", &dropped_)) continue;
    std::lock_guard<std::mutex> lock(mutex_);
    Twin& twin = twins_[state.twin_id().to_string()];
    twin.state = state;
    ++twin.state_seq;
  }
  msg::EpisodeMetrics m;
  while (metrics_.Take(&m)) {
    if (!Named(m.twin_id().to_string(), "metrics", &dropped_)) continue;
    std::lock_guard<std::mutex> lock(mutex_);
    Twin& twin = twins_[m.twin_id().to_string()];
    twin.metrics.push_back(m);
    while (twin.metrics.size() > options_.max_metrics) twin.metrics.pop_front();
  }
  msg::TrackingReference reference;
  while (references_.Take(&reference)) {
    if (reference.p_desired().size() % 3 != 0) continue;  // not a path
    if (!Named(reference.twin_id().to_string(), "reference", &dropped_)) continue;
    reference.trajectory(util::Printable(reference.trajectory().to_string(), 200));
    std::lock_guard<std::mutex> lock(mutex_);
    Twin& twin = twins_[reference.twin_id().to_string()];
    twin.reference = reference;
    ++twin.reference_seq;
  }
  msg::Disturbance d;
  while (disturbances_.Take(&d)) {
    const std::string id = d.disturbance_id().to_string();
    if (!Named(d.twin_id().to_string(), "disturbance", &dropped_)) continue;
    // The twin refuses a disturbance whose id is not valid: none to show.
    if (!sim::IsValidId(id) && !(d.cancel() && id == "*")) continue;
    std::lock_guard<std::mutex> lock(mutex_);
    Twin& twin = twins_[d.twin_id().to_string()];
    if (d.cancel()) {
      if (id == "*") {
        twin.disturbances.clear();
      } else {
        twin.disturbances.erase(id);
      }
      continue;
    }
    twin.disturbances[id] = Held{d, twin.state ? twin.state->t() : 0.0};
  }
}

json TwinView::JointPositions(const sim::ArmModel& model, const sim::Vector3& q) {
  const double l1 = model.link_length(0), l2 = model.link_length(1);
  const double r2 = l2 * std::cos(q(1));
  const sim::Vector3 elbow(r2 * std::cos(q(0)), r2 * std::sin(q(0)), l1 + l2 * std::sin(q(1)));
  const sim::Vector3 tip = sim::ForwardKinematics(model, q);
  return json::array({json::array({0.0, 0.0, 0.0}), json::array({0.0, 0.0, l1}),
                      json::array({elbow(0), elbow(1), elbow(2)}), json::array({tip(0), tip(1), tip(2)})});
}

json TwinView::Twins() const {
  std::lock_guard<std::mutex> lock(mutex_);
  json list = json::array();
  const auto now = Clock::now();
  for (const auto& [id, twin] : twins_) {
    if (!twin.status) continue;
    const msg::ServiceStatus& s = *twin.status;
    list.push_back({
        {"id", id},
        {"health", ToString(s.health())},
        {"mode", ToString(s.mode())},
        {"episode", s.episode()},
        {"step", s.step()},
        {"commands_accepted", s.commands_accepted()},
        {"commands_rejected", s.commands_rejected()},
        {"resets_accepted", s.resets_accepted()},
        {"resets_rejected", s.resets_rejected()},
        {"disturbances_active", s.active_disturbances()},
        {"disturbances_accepted", s.disturbances_accepted()},
        {"disturbances_rejected", s.disturbances_rejected()},
        {"missed_deadlines", s.missed_deadlines()},
        {"stale_periods", s.stale_periods()},
        {"last_rejection", s.last_rejection().to_string()},
        {"last_disturbance", s.last_disturbance_id().to_string()},
        {"age_s", std::chrono::duration<double>(now - twin.status_time).count()},
    });
  }
  return {{"twins", list}};
}

std::optional<json> TwinView::StateAfter(const std::string& id, std::uint64_t* seq) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = twins_.find(id);
  if (it == twins_.end() || !it->second.state || it->second.state_seq == *seq) return std::nullopt;
  *seq = it->second.state_seq;
  const msg::JointState& s = *it->second.state;
  // Point k of the episode's announced path is the desired tip at step k.
  json reference = nullptr, error = nullptr;
  const auto& path = it->second.reference;
  if (path && path->episode() == s.episode() && s.step() >= 0 &&
      3 * static_cast<std::size_t>(s.step()) + 2 < path->p_desired().size()) {
    const double* p = path->p_desired().data() + 3 * s.step();
    reference = json::array({p[0], p[1], p[2]});
    error = std::sqrt(std::pow(s.p_WE()[0] - p[0], 2) + std::pow(s.p_WE()[1] - p[1], 2) +
                      std::pow(s.p_WE()[2] - p[2], 2));
  }
  return json{
      {"twin", id},
      {"episode", s.episode()},
      {"step", s.step()},
      {"t", s.t()},
      {"q", Array(s.q())},
      {"joints", JointPositions(options_.model, ToVector(s.q()))},
      {"p_WE", Array(s.p_WE())},
      {"tau", Array(s.applied_torque())},
      {"disturbance_torque", Array(s.disturbance_torque())},
      {"limit", s.limit_violated()},
      {"command_step", s.command_step()},
      {"command_latency_s", s.command_latency()},
      {"command_stale", s.command_stale()},
      {"reference", reference},
      {"error_m", error},
  };
}

json TwinView::Disturbances(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  json list = json::array();
  const auto it = twins_.find(id);
  if (it == twins_.end()) return {{"twin", id}, {"disturbances", list}};
  const Twin& twin = it->second;
  const std::int64_t step = twin.state ? twin.state->step() : 0;
  const double t = twin.state ? twin.state->t() : 0.0;
  for (const auto& [name, held] : twin.disturbances) {
    const msg::Disturbance& d = held.message;
    const bool active = d.now() ? t < held.received_t + d.duration()
                                : step >= d.start_step() && (d.end_step() < 0 || step < d.end_step());
    const auto& v = d.values();
    list.push_back({
        {"id", name},
        {"kind", d.kind() == msg::DISTURBANCE_EE_WRENCH ? "ee_wrench" : "joint_torque"},
        {"shape", ShapeName(d.shape())},
        {"values", json::array({v[0], v[1], v[2], v[3], v[4], v[5]})},
        {"start_step", d.start_step()},
        {"end_step", d.end_step()},
        {"now", d.now()},
        {"duration", d.duration()},
        {"active", active},
    });
  }
  return {{"twin", id}, {"disturbances", list}};
}

json TwinView::Metrics(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  json list = json::array();
  const auto it = twins_.find(id);
  if (it != twins_.end()) {
    for (const msg::EpisodeMetrics& m : it->second.metrics) {
      list.push_back({{"stage", m.stage()},
                      {"episode", m.episode()},
                      {"rmse_m", m.position_rmse()},
                      {"return", m.episode_return()},
                      {"steps", m.steps()}});
    }
  }
  return {{"twin", id}, {"episodes", list}};
}

std::optional<json> TwinView::ReferenceAfter(const std::string& id, std::uint64_t* seq) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = twins_.find(id);
  if (it == twins_.end() || !it->second.reference || it->second.reference_seq == *seq) return std::nullopt;
  *seq = it->second.reference_seq;
  const msg::TrackingReference& r = *it->second.reference;
  json points = json::array();
  for (std::size_t k = 0; k + 2 < r.p_desired().size(); k += 3) {
    points.push_back(json::array({r.p_desired()[k], r.p_desired()[k + 1], r.p_desired()[k + 2]}));
  }
  return json{{"twin", id}, {"episode", r.episode()}, {"trajectory", r.trajectory().to_string()}, {"points", points}};
}

msg::Disturbance TwinView::ParseDisturb(const json& body, const sim::ArmModel& model) {
  const std::string twin = Field<std::string>(body, "twin");
  sim::CheckId(twin, "twin");
  // The body is a sim::DisturbanceRequest beside its twin: its fields, and
  // their rules and messages, are those of every other door.
  json fields = body;
  fields.erase("twin");
  sim::DisturbanceRequest request;
  util::ReadFields(fields, "", &request);
  // The twin's own check, so that the page hears of a bad input at once
  // (the twin would reject it all the same). The step and period only place
  // a `now` window, which the twin places itself on its own clock.
  sim::ToProfile(request, 0, 1.0, model.max_disturbance);
  return ToDisturbanceMessage(twin, request);
}

msg::Disturbance TwinView::ParseCancel(const json& body) {
  const std::string twin = Field<std::string>(body, "twin");
  sim::CheckId(twin, "twin");
  const bool all = body.contains("all") && Field<bool>(body, "all");
  const std::string id = all ? "*" : Field<std::string>(body, "id");
  sim::CheckId(id, "id", true);
  msg::Disturbance d;
  d.twin_id(twin);
  d.disturbance_id(id);
  d.cancel(true);
  CheckCancel(d);
  return d;
}

TwinView::Sent TwinView::Disturb(const json& body, std::chrono::milliseconds timeout) {
  const msg::Disturbance d = ParseDisturb(body, options_.model);
  return Publish(d.twin_id().to_string(), d, timeout);
}

TwinView::Sent TwinView::Cancel(const json& body, std::chrono::milliseconds timeout) {
  const msg::Disturbance d = ParseCancel(body);
  return Publish(d.twin_id().to_string(), d, timeout);
}

TwinView::Sent TwinView::Publish(const std::string& twin, const msg::Disturbance& message,
                                 std::chrono::milliseconds timeout) {
  Sent sent{message.disturbance_id().to_string(), std::nullopt};
  std::unique_lock<std::mutex> lock(mutex_);
  const auto found = twins_.find(twin);
  const std::optional<msg::ServiceStatus> before =
      found != twins_.end() ? found->second.status : std::optional<msg::ServiceStatus>();
  writer_.Write(message);
  if (!before) return sent;
  std::optional<DisturbanceVerdict> heard;
  status_arrived_.wait_for(lock, timeout, [&] {
    heard = VerdictOf(*before, *twins_[twin].status, sent.id);
    return heard.has_value();
  });
  if (!heard) {
    heard = DisturbanceVerdict{DisturbanceVerdict::Outcome::kNoAnswer,
                               "twin '" + twin + "' did not acknowledge '" + sent.id + "' within " +
                                   util::ShowValue(std::chrono::duration<double>(timeout).count()) + " s",
                               twins_[twin].status};
  }
  sent.verdict = heard;
  return sent;
}

}  // namespace armtwin::services
