#include "agent/task/tracking_task.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace armtwin::agent {
namespace {

// x / scale per joint, squashed by `transform` and held within ±clip.
sim::Vector3 Feature(const sim::Vector3& x, const sim::Vector3& scale, const ObservationConfig& o, bool symlog) {
  sim::Vector3 y = x.cwiseQuotient(scale);
  if (symlog) y = y.unaryExpr([](double v) { return std::copysign(std::log1p(std::abs(v)), v); });
  return o.clip > 0.0 ? sim::Vector3(y.cwiseMax(-o.clip).cwiseMin(o.clip)) : y;
}

// Writes `values` at `pair`'s joints into s(at), s(at + 1), ...
template <int N>
void Put(const PairJoints<N>& pair, const sim::Vector3& values, int at, Vector* s) {
  for (int i = 0; i < N; ++i) (*s)(at + i) = static_cast<float>(values(pair.joints[i]));
}

// The blocks [e, ė, ∫e] of `pair`'s joints.
template <int N>
void PutErrors(const PairJoints<N>& pair, const StateLayout& l, const sim::Vector3& e, const sim::Vector3& ed,
               const sim::Vector3& ie, Vector* s) {
  Put(pair, e, l.error, s);
  Put(pair, ed, l.rate, s);
  Put(pair, ie, l.integral, s);
}

}  // namespace

void Validate(const TaskConfig& config) { util::ValidateFields(config, "task"); }

Rewards ComputeRewards(const RewardConfig& c, const sim::Vector3& e, const sim::Vector3& ed,
                       const sim::Vector3& edd, const sim::Vector3& integral, const sim::Vector3& e_p,
                       const sim::Vector3& torque_change) {
  // Each pair's terms are of its own joints (agent/task/pair_layout.h).
  const auto precision = [&c](const auto& pair_error) {
    return c.precision > 0.0 ? c.precision * (pair_error.array().abs() / c.precision_scale).log1p().sum() : 0.0;
  };
  const double e1 = -c.a * kPair1.Of(e).lpNorm<1>() - c.b * kPair1.Of(ed).lpNorm<1>() -
                    c.c * kPair1.Of(edd).lpNorm<1>() - precision(kPair1.Of(e));
  const double e2 = -c.a * kPair2.Of(e).lpNorm<1>() - c.b * kPair2.Of(ed).lpNorm<1>() -
                    c.c * kPair2.Of(edd).lpNorm<1>() - precision(kPair2.Of(e));
  Rewards r;
  r.r1 = std::max(e1, -20.0 * c.alpha) + std::max(-c.d * kPair1.Of(integral).lpNorm<1>(), -20.0 * c.alpha);
  // The reading of (8) in docs/architecture.md: the second term clipped like (7)'s.
  r.r2 = -c.f * e_p.lpNorm<1>() + std::max(e2, -20.0 * c.beta) +
         std::max(-c.h * kPair2.Of(integral).lpNorm<1>(), -20.0 * c.beta);
  const sim::Vector3 charge = c.g.cwiseProduct(torque_change.cwiseAbs());
  if (kPair1.Of(c.g).sum() > 0.0) r.r1 += std::max(-kPair1.Of(charge).sum(), -20.0 * c.alpha);
  if (kPair2.Of(c.g).sum() > 0.0) r.r2 += std::max(-kPair2.Of(charge).sum(), -20.0 * c.beta);
  return r;
}

Rewards WorstRewards(const RewardConfig& c, double reach) {
  Rewards r;
  r.r1 = -40.0 * c.alpha;
  r.r2 = -c.f * 2.0 * std::sqrt(3.0) * reach - 40.0 * c.beta;
  if (kPair1.Of(c.g).sum() > 0.0) r.r1 -= 20.0 * c.alpha;
  if (kPair2.Of(c.g).sum() > 0.0) r.r2 -= 20.0 * c.beta;
  return r;
}

TrackingTask::TrackingTask(const TaskConfig& config, const sim::Trajectory& trajectory)
    : config_(config),
      trajectory_(trajectory),
      // s2 has the reference features with desired_pair2, the load ones
      // with load_pair2.
      layout1_(LayoutOf(kPair1.size(), config.observation.desired, config.observation.load,
                        config.observation.desired_acceleration,
                        config.observation.load && config.observation.pending_command,
                        config.observation.load && config.observation.command_lateness,
                        config.observation.load && config.observation.load_trend &&
                            config.observation.load_trend_pair1)),
      layout2_(LayoutOf(kPair2.size(), config.observation.desired && config.observation.desired_pair2,
                        config.observation.load && config.observation.load_pair2,
                        config.observation.load && config.observation.load_pair2 &&
                            config.observation.desired_acceleration,
                        config.observation.load && config.observation.load_pair2 &&
                            config.observation.pending_command,
                        config.observation.load && config.observation.load_pair2 &&
                            config.observation.command_lateness,
                        config.observation.load && config.observation.load_pair2 &&
                            config.observation.load_trend)),
      symlog_(config.observation.transform == ObservationTransform::kSymlog) {
  Validate(config_);
  s1_.resize(state1_size());
  s2_.resize(state2_size());
}

void TrackingTask::Measure(const sim::TwinState& state) {
  const auto k = static_cast<std::size_t>(std::min<std::int64_t>(
      state.step, static_cast<std::int64_t>(trajectory_.size()) - 1));
  const sim::TrajectoryPoint& ref = trajectory_.points()[k];
  e_ = ref.q - state.q;
  ed_ = ref.qd - state.qd;
  edd_ = ref.qdd - state.qdd;
  e_p_ = ref.p_WE - state.p_WE;
  qdd_before_ = qdd_;
  torque_before_ = torque_;
  qdd_ = state.qdd;
  torque_ = state.applied_torque;
  step_ = state.step;
}

void TrackingTask::Begin(const sim::TwinState& state) {
  integral_.setZero();
  // What held the start (sim::TwinConfig::start_held; zero without it)
  // counts as the last command and the last torque: the increments take
  // over from it, as a controller taking over without a bump.
  torque_ = state.applied_torque;
  command_ = torque_;
  commands_before_ = {torque_, torque_};
  lateness_ = 0.0;
  commanded_e_.setZero();
  commanded_ed_.setZero();
  commanded_e_before_.setZero();
  commanded_ed_before_.setZero();
  qdd_.setZero();
  sum_sq_ = max_error_ = 0.0;
  counted_ = 0;
  return1_ = return2_ = 0.0;
  Measure(state);
  BuildStates();
}

Rewards TrackingTask::Advance(const sim::TwinState& state) {
  const sim::Vector3 torque_before = torque_;
  commanded_e_before_ = commanded_e_;
  commanded_ed_before_ = commanded_ed_;
  commanded_e_ = e_;
  commanded_ed_ = ed_;
  Measure(state);
  if (config_.observation.command_lateness) MeasureLateness();
  integral_ += e_ * trajectory_.control_period();
  const double limit = config_.observation.integral_limit;
  if (limit > 0.0) integral_ = integral_.cwiseMax(-limit).cwiseMin(limit);
  const double err = e_p_.norm();
  sum_sq_ += err * err;
  max_error_ = std::max(max_error_, err);
  ++counted_;
  // The first period has no torque before it to change from.
  const sim::Vector3 torque_change = step_ > 1 ? sim::Vector3(torque_ - torque_before) : sim::Vector3::Zero();
  const Rewards r = ComputeRewards(config_.reward, e_, ed_, edd_, integral_, e_p_, torque_change);
  return1_ += r.r1;
  return2_ += r.r2;
  BuildStates();
  return r;
}

namespace {

// The rows of a state of layout `l` an actor sees: all but the load
// block's torques when `actor_torque` is off.
std::vector<int> ActorRows(const StateLayout& l, int joints, bool actor_torque) {
  std::vector<int> rows;
  for (int i = 0; i < l.size; ++i) {
    const bool torque = l.load >= 0 && i >= l.load && i < l.load + joints;
    if (!torque || actor_torque) rows.push_back(i);
  }
  return rows;
}

}  // namespace

std::vector<int> TrackingTask::actor1_inputs() const {
  return ActorRows(layout1_, kPair1.size(), config_.observation.actor_torque);
}

std::vector<int> TrackingTask::actor2_inputs() const {
  if (layout2_.load < 0) return {};
  return ActorRows(layout2_, kPair2.size(), config_.observation.actor_torque);
}

namespace {

// The anchor map over `inputs` (rows of a state of layout `l`, `joints`
// joints): see TrackingTask::actor1_anchor.
std::vector<int> AnchorOf(const StateLayout& l, int joints, const std::vector<int>& inputs) {
  const auto position = [&](int row) {
    const auto it = std::find(inputs.begin(), inputs.end(), row);
    return it == inputs.end() ? -1 : static_cast<int>(it - inputs.begin());
  };
  std::vector<int> map;
  for (std::size_t p = 0; p < inputs.size(); ++p) {
    const int row = inputs[p];
    if (row < l.integral + joints) {
      map.push_back(-1);  // e, ė, ∫e
    } else if (l.load >= 0 && row >= l.load + joints && row < l.load + 2 * joints) {
      const int joint = row - (l.load + joints);
      map.push_back(l.desired_acceleration >= 0 ? position(l.desired_acceleration + joint) : -1);
    } else if (l.trend >= 0 && row >= l.trend + joints && row < l.trend + 2 * joints) {
      // The acceleration before the last, like the last one.
      const int joint = row - (l.trend + joints);
      map.push_back(l.desired_acceleration >= 0 ? position(l.desired_acceleration + joint) : -1);
    } else {
      map.push_back(static_cast<int>(p));
    }
  }
  return map;
}

std::vector<int> AllRows(int n) {
  std::vector<int> rows(static_cast<std::size_t>(n));
  std::iota(rows.begin(), rows.end(), 0);
  return rows;
}

}  // namespace

std::vector<int> TrackingTask::actor1_anchor() const {
  return AnchorOf(layout1_, kPair1.size(), actor1_inputs());
}

std::vector<int> TrackingTask::actor2_anchor() const {
  const std::vector<int> inputs = actor2_inputs();
  return AnchorOf(layout2_, kPair2.size(), inputs.empty() ? AllRows(layout2_.size) : inputs);
}

double TrackingTask::position_rmse() const {
  return counted_ > 0 ? std::sqrt(sum_sq_ / static_cast<double>(counted_)) : 0.0;
}

void TrackingTask::MeasureLateness() {
  // The torque that acted is a·older + (1 − a)·newer for the pair of
  // consecutive commands that acted over the period: fit a for the last
  // two and for the two before, keep the closer fit.
  const auto fit = [this](const sim::Vector3& older, const sim::Vector3& newer) {
    const sim::Vector3 span = older - newer;
    const double norm2 = span.squaredNorm();
    if (norm2 < 1e-10) return std::pair<double, double>{-1.0, 0.0};  // too alike to tell
    const double a = std::clamp((torque_ - newer).dot(span) / norm2, 0.0, 1.0);
    return std::pair<double, double>{a, (torque_ - (newer + a * span)).squaredNorm()};
  };
  const auto [a1, r1] = fit(commands_before_[0], command_);
  const auto [a2, r2] = fit(commands_before_[1], commands_before_[0]);
  if (a1 >= 0.0 && (a2 < 0.0 || r1 <= r2)) {
    lateness_ = a1;
  } else if (a2 >= 0.0) {
    lateness_ = 1.0 + a2;
  }
}

void TrackingTask::BuildStates() {
  const ObservationConfig& o = config_.observation;
  const sim::Vector3 e = Feature(e_, o.ErrorScales(), o, symlog_);
  const sim::Vector3 ed = Feature(ed_, o.RateScales(), o, symlog_);
  const sim::Vector3 ie = Feature(integral_, o.IntegralScales(), o, symlog_);
  PutErrors(kPair1, layout1_, e, ed, ie, &s1_);
  PutErrors(kPair2, layout2_, e, ed, ie, &s2_);
  if (layout1_.load >= 0) {
    Put(kPair1, Feature(torque_, sim::Vector3::Constant(o.torque_scale), o, symlog_), layout1_.load, &s1_);
    Put(kPair1, Feature(qdd_, sim::Vector3::Constant(o.acceleration_scale), o, symlog_), layout1_.load + kPair1.size(), &s1_);
  }
  if (layout2_.load >= 0) {
    Put(kPair2, Feature(torque_, sim::Vector3::Constant(o.torque_scale), o, symlog_), layout2_.load, &s2_);
    Put(kPair2, Feature(qdd_, sim::Vector3::Constant(o.acceleration_scale), o, symlog_), layout2_.load + kPair2.size(), &s2_);
  }
  // The reference for the period about to be commanded (point k + 1).
  const auto next = static_cast<std::size_t>(std::min<std::int64_t>(
      step_ + 1, static_cast<std::int64_t>(trajectory_.size()) - 1));
  const sim::TrajectoryPoint& ref = trajectory_.points()[next];
  if (layout1_.desired_acceleration >= 0) {
    Put(kPair1, Feature(ref.qdd, sim::Vector3::Constant(o.acceleration_scale), o, symlog_), layout1_.desired_acceleration, &s1_);
  }
  if (layout2_.desired_acceleration >= 0) {
    Put(kPair2, Feature(ref.qdd, sim::Vector3::Constant(o.acceleration_scale), o, symlog_), layout2_.desired_acceleration, &s2_);
  }
  if (layout1_.pending >= 0 || layout2_.pending >= 0) {
    const sim::Vector3 pending = Feature(command_ - torque_, sim::Vector3::Constant(o.torque_scale), o, symlog_);
    if (layout1_.pending >= 0) Put(kPair1, pending, layout1_.pending, &s1_);
    if (layout2_.pending >= 0) Put(kPair2, pending, layout2_.pending, &s2_);
  }
  if (layout1_.lateness >= 0) s1_(layout1_.lateness) = static_cast<float>(lateness_);
  if (layout2_.lateness >= 0) s2_(layout2_.lateness) = static_cast<float>(lateness_);
  if (layout1_.trend >= 0 || layout2_.trend >= 0) {
    const sim::Vector3 change =
        Feature(torque_ - torque_before_, sim::Vector3::Constant(o.torque_scale), o, symlog_);
    const sim::Vector3 before = Feature(qdd_before_, sim::Vector3::Constant(o.acceleration_scale), o, symlog_);
    if (layout1_.trend >= 0) {
      Put(kPair1, change, layout1_.trend, &s1_);
      Put(kPair1, before, layout1_.trend + kPair1.size(), &s1_);
    }
    if (layout2_.trend >= 0) {
      Put(kPair2, change, layout2_.trend, &s2_);
      Put(kPair2, before, layout2_.trend + kPair2.size(), &s2_);
    }
  }
  if (layout1_.desired < 0) return;
  // The pose of the pitch links (absolute angles of links 2 and 3): the
  // gravity torque's shape.
  const double q2 = ref.q(1), q23 = ref.q(1) + ref.q(2);
  const float features[kDesiredFeatures] = {
      static_cast<float>(std::sin(q2)),  static_cast<float>(std::cos(q2)),
      static_cast<float>(std::sin(q23)), static_cast<float>(std::cos(q23)),
      static_cast<float>(ref.qd(0)),     static_cast<float>(ref.qd(1)),
      static_cast<float>(ref.qd(2))};
  for (int i = 0; i < kDesiredFeatures; ++i) {
    s1_(layout1_.desired + i) = features[i];
    if (layout2_.desired >= 0) s2_(layout2_.desired + i) = features[i];
  }
}

}  // namespace armtwin::agent
