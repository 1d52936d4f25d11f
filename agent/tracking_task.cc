#include "agent/tracking_task.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace armtwin::agent {
namespace {

// Number of reference features appended when ObservationConfig::desired:
// sin and cos of θd2 and θd2 + θd3, and the three desired rates.
constexpr int kDesiredFeatures = 7;
// ObservationConfig::load: τ2, τ3 applied and q̈2, q̈3.
constexpr int kLoadFeatures = 4;

void Require(bool ok, const std::string& key, const std::string& rule, double value) {
  if (!ok) throw std::invalid_argument(key + ": must be " + rule + ", got " + std::to_string(value));
}

}  // namespace

void Validate(const TaskConfig& config) {
  const RewardConfig& r = config.reward;
  auto non_negative = [](double x) { return std::isfinite(x) && x >= 0.0; };
  auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  Require(non_negative(r.a), "task.reward.a", ">= 0", r.a);
  Require(non_negative(r.b), "task.reward.b", ">= 0", r.b);
  Require(non_negative(r.c), "task.reward.c", ">= 0", r.c);
  Require(non_negative(r.d), "task.reward.d", ">= 0", r.d);
  Require(non_negative(r.f), "task.reward.f", ">= 0", r.f);
  Require(non_negative(r.h), "task.reward.h", ">= 0", r.h);
  Require(positive(r.alpha), "task.reward.alpha", "> 0", r.alpha);
  Require(positive(r.beta), "task.reward.beta", "> 0", r.beta);
  const ObservationConfig& o = config.observation;
  Require(positive(o.error_scale), "task.observation.error_scale", "> 0", o.error_scale);
  Require(positive(o.rate_scale), "task.observation.rate_scale", "> 0", o.rate_scale);
  Require(positive(o.integral_scale), "task.observation.integral_scale", "> 0", o.integral_scale);
  Require(non_negative(o.integral_limit), "task.observation.integral_limit", ">= 0", o.integral_limit);
  Require(non_negative(o.clip), "task.observation.clip", ">= 0", o.clip);
  Require(positive(o.torque_scale), "task.observation.torque_scale", "> 0", o.torque_scale);
  Require(positive(o.acceleration_scale), "task.observation.acceleration_scale", "> 0", o.acceleration_scale);
  if (o.transform != "linear" && o.transform != "symlog") {
    throw std::invalid_argument("task.observation.transform: must be linear or symlog, got '" + o.transform + "'");
  }
}

Rewards ComputeRewards(const RewardConfig& c, const sim::Vector3& e, const sim::Vector3& ed,
                       const sim::Vector3& edd, const sim::Vector3& integral, const sim::Vector3& e_p) {
  // Pair 1: joints 2 and 3 (indices 1, 2); pair 2: joint 1 (index 0).
  const double e1 = -c.a * e.tail<2>().lpNorm<1>() - c.b * ed.tail<2>().lpNorm<1>() -
                    c.c * edd.tail<2>().lpNorm<1>();
  const double e2 = -c.a * std::abs(e(0)) - c.b * std::abs(ed(0)) - c.c * std::abs(edd(0));
  Rewards r;
  r.r1 = std::max(e1, -20.0 * c.alpha) + std::max(-c.d * integral.tail<2>().lpNorm<1>(), -20.0 * c.alpha);
  // The reading of (8) in docs/architecture.md: the second term clipped like (7)'s.
  r.r2 = -c.f * e_p.lpNorm<1>() + std::max(e2, -20.0 * c.beta) +
         std::max(-c.h * std::abs(integral(0)), -20.0 * c.beta);
  return r;
}

Rewards WorstRewards(const RewardConfig& c, double reach) {
  Rewards r;
  r.r1 = -40.0 * c.alpha;
  r.r2 = -c.f * 2.0 * std::sqrt(3.0) * reach - 40.0 * c.beta;
  return r;
}

TrackingTask::TrackingTask(const TaskConfig& config, const sim::Trajectory& trajectory)
    : config_(config), trajectory_(trajectory) {
  Validate(config_);
  s1_.resize(state1_size());
  s2_.resize(state2_size());
}

int TrackingTask::state1_size() const {
  return 6 + (config_.observation.desired ? kDesiredFeatures : 0) + (config_.observation.load ? kLoadFeatures : 0);
}
int TrackingTask::state2_size() const {
  return 3 + (config_.observation.desired && config_.observation.desired_pair2 ? kDesiredFeatures : 0);
}

void TrackingTask::Measure(const sim::TwinState& state) {
  const auto k = static_cast<std::size_t>(std::min<std::int64_t>(
      state.step, static_cast<std::int64_t>(trajectory_.size()) - 1));
  const sim::TrajectoryPoint& ref = trajectory_.points()[k];
  e_ = ref.q - state.q;
  ed_ = ref.qd - state.qd;
  edd_ = ref.qdd - state.qdd;
  e_p_ = ref.p_WE - state.p_WE;
  qdd_ = state.qdd;
  torque_ = state.applied_torque;
  step_ = state.step;
}

void TrackingTask::Begin(const sim::TwinState& state) {
  integral_.setZero();
  sum_sq_ = max_error_ = 0.0;
  counted_ = 0;
  return1_ = return2_ = 0.0;
  Measure(state);
  BuildStates();
}

Rewards TrackingTask::Advance(const sim::TwinState& state) {
  Measure(state);
  integral_ += e_ * trajectory_.control_period();
  const double limit = config_.observation.integral_limit;
  if (limit > 0.0) integral_ = integral_.cwiseMax(-limit).cwiseMin(limit);
  const double err = e_p_.norm();
  sum_sq_ += err * err;
  max_error_ = std::max(max_error_, err);
  ++counted_;
  const Rewards r = ComputeRewards(config_.reward, e_, ed_, edd_, integral_, e_p_);
  return1_ += r.r1;
  return2_ += r.r2;
  BuildStates();
  return r;
}

double TrackingTask::position_rmse() const {
  return counted_ > 0 ? std::sqrt(sum_sq_ / static_cast<double>(counted_)) : 0.0;
}

void TrackingTask::BuildStates() {
  const ObservationConfig& o = config_.observation;
  const bool symlog = o.transform == "symlog";
  const auto scaled = [&o, symlog](const sim::Vector3& x, double scale) -> sim::Vector3 {
    sim::Vector3 y = x / scale;
    if (symlog) y = y.unaryExpr([](double v) { return std::copysign(std::log1p(std::abs(v)), v); });
    return o.clip > 0.0 ? sim::Vector3(y.cwiseMax(-o.clip).cwiseMin(o.clip)) : y;
  };
  const sim::Vector3 e = scaled(e_, o.error_scale);
  const sim::Vector3 ed = scaled(ed_, o.rate_scale);
  const sim::Vector3 ie = scaled(integral_, o.integral_scale);
  s1_(0) = static_cast<float>(e(1));
  s1_(1) = static_cast<float>(e(2));
  s1_(2) = static_cast<float>(ed(1));
  s1_(3) = static_cast<float>(ed(2));
  s1_(4) = static_cast<float>(ie(1));
  s1_(5) = static_cast<float>(ie(2));
  s2_(0) = static_cast<float>(e(0));
  s2_(1) = static_cast<float>(ed(0));
  s2_(2) = static_cast<float>(ie(0));
  int next_feature = 6;
  if (o.load) {
    // After the reference features when both are on.
    next_feature += o.desired ? kDesiredFeatures : 0;
    const sim::Vector3 tau = scaled(torque_, o.torque_scale);
    const sim::Vector3 acc = scaled(qdd_, o.acceleration_scale);
    s1_(next_feature + 0) = static_cast<float>(tau(1));
    s1_(next_feature + 1) = static_cast<float>(tau(2));
    s1_(next_feature + 2) = static_cast<float>(acc(1));
    s1_(next_feature + 3) = static_cast<float>(acc(2));
  }
  if (!o.desired) return;
  // The reference for the period about to be commanded (point k + 1).
  const auto next = static_cast<std::size_t>(std::min<std::int64_t>(
      step_ + 1, static_cast<std::int64_t>(trajectory_.size()) - 1));
  const sim::TrajectoryPoint& ref = trajectory_.points()[next];
  const double q2 = ref.q(1), q23 = ref.q(1) + ref.q(2);
  const float features[kDesiredFeatures] = {
      static_cast<float>(std::sin(q2)),  static_cast<float>(std::cos(q2)),
      static_cast<float>(std::sin(q23)), static_cast<float>(std::cos(q23)),
      static_cast<float>(ref.qd(0)),     static_cast<float>(ref.qd(1)),
      static_cast<float>(ref.qd(2))};
  for (int i = 0; i < kDesiredFeatures; ++i) {
    s1_(6 + i) = features[i];
    if (o.desired_pair2) s2_(3 + i) = features[i];
  }
}

}  // namespace armtwin::agent
