#include "agent/rl/ddpg.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace armtwin::agent {
namespace {

std::vector<int> Layers(int in, const std::vector<int>& hidden, int out) {
  std::vector<int> sizes{in};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(out);
  return sizes;
}

// OU's σ for a stationary standard deviation of 1 (in units of the scale)
// with x ← (1 − θ)x + σN: Var = σ² / (1 − (1 − θ)²).
double OuSigma(double theta) { return std::sqrt(theta * (2.0 - theta)); }

// The actor's input size, after checking its rows of the state.
int CheckedActorInputs(int state_size, const std::vector<int>& rows) {
  for (int r : rows) {
    if (r < 0 || r >= state_size) {
      throw std::invalid_argument("actor input row " + std::to_string(r) + " is outside the state's [0, " +
                                  std::to_string(state_size) + ")");
    }
  }
  return rows.empty() ? state_size : static_cast<int>(rows.size());
}

// The anchor map, after checking it against the actor's input size.
std::vector<int> CheckedAnchor(bool anchored, int inputs, std::vector<int> anchor) {
  if (!anchored) return {};
  if (static_cast<int>(anchor.size()) != inputs) {
    throw std::invalid_argument("anchor: " + std::to_string(anchor.size()) + " rows for an actor of " +
                                std::to_string(inputs) + " inputs");
  }
  for (int r : anchor) {
    if (r < -1 || r >= inputs) {
      throw std::invalid_argument("anchor row " + std::to_string(r) + " is outside [-1, " + std::to_string(inputs) +
                                  ")");
    }
  }
  return anchor;
}

}  // namespace

void Validate(const DdpgConfig& c, const std::string& prefix) { util::ValidateFields(c, prefix); }

DdpgAgent::DdpgAgent(int state_size, int action_size, const Vector& action_scale, const DdpgConfig& config,
                     Rng& rng, std::vector<int> actor_inputs, std::vector<int> anchor)
    : config_(config),
      action_scale_(action_scale),
      inv_action_scale_(action_scale.cwiseInverse()),
      state_size_(state_size),
      action_size_(action_size),
      actor_inputs_(std::move(actor_inputs)),
      // Construction order fixes the draw order from rng: actor, critic 1,
      // critic 2; targets start as copies.
      actor_(Layers(CheckedActorInputs(state_size, actor_inputs_), config.hidden, action_size),
             OutputActivation::kTanh, action_scale, rng),
      actor_target_(actor_),
      critic1_(Layers(state_size + action_size, config.hidden, 1), OutputActivation::kLinear, Vector(), rng),
      critic1_target_(critic1_),
      critic2_(config.td3 ? Mlp(Layers(state_size + action_size, config.hidden, 1), OutputActivation::kLinear,
                                Vector(), rng)
                          : critic1_),
      critic2_target_(critic2_),
      actor_adam_(actor_.num_params(), static_cast<float>(config.actor_lr)),
      critic1_adam_(critic1_.num_params(), static_cast<float>(config.critic_lr)),
      critic2_adam_(critic2_.num_params(), static_cast<float>(config.critic_lr)),
      buffer_(config.buffer_size, state_size, action_size),
      ou_(1, OrnsteinUhlenbeckNoise(action_size, config.ou_theta, OuSigma(config.ou_theta), 1.0)),
      gaussian_(action_size, 1.0),
      pending_(1) {
  Validate(config_, "ddpg");
  anchor_ = CheckedAnchor(config_.anchor, actor_.input_size(), std::move(anchor));
  if (action_scale_.size() != action_size || !(action_scale_.array() > 0.0f).all()) {
    throw std::invalid_argument("action scale must have " + std::to_string(action_size) + " positive entries");
  }
}

int UpdatesDue(double updates_per_step, std::int64_t steps_before, std::int64_t steps_after) {
  // A small slack keeps a product that should be an integer (3 × 0.1 …)
  // from rounding down below it.
  const auto due = [&](std::int64_t steps) {
    return static_cast<std::int64_t>(std::floor(static_cast<double>(steps) * updates_per_step + 1e-9));
  };
  return static_cast<int>(due(steps_after) - due(steps_before));
}

void DdpgAgent::SetStreams(int streams) {
  if (streams < 1) throw std::invalid_argument("streams must be at least 1, got " + std::to_string(streams));
  ou_.assign(static_cast<std::size_t>(streams), ou_.front());
  for (OrnsteinUhlenbeckNoise& n : ou_) n.Reset();
  pending_.assign(static_cast<std::size_t>(streams), {});
}

Vector DdpgAgent::Act(const Vector& s, bool explore, Rng& rng, int stream) {
  if (explore && buffer_.size() < config_.random_steps) {
    Vector a(action_size_);
    for (int i = 0; i < action_size_; ++i) {
      a(i) = static_cast<float>(rng.Uniform(-1.0, 1.0)) * action_scale_(i);
    }
    return a;
  }
  const Vector x = actor_inputs_.empty() ? s : Vector(s(actor_inputs_));
  Vector a = actor_.Forward(x);
  if (!anchor_.empty()) {
    Matrix x_anchor;
    AnchorInto(x, &x_anchor);
    a -= actor_.Forward(Vector(x_anchor.col(0)));
    a = a.cwiseMax(-action_scale_).cwiseMin(action_scale_);
  }
  if (explore && config_.noise_sigma > 0.0) {
    const Vector& n = config_.noise == NoiseKind::kOu ? ou_.at(static_cast<std::size_t>(stream)).Sample(rng)
                                                      : gaussian_.Sample(rng);
    a += (static_cast<float>(config_.noise_sigma) * n).cwiseProduct(action_scale_);
    a = a.cwiseMax(-action_scale_).cwiseMin(action_scale_);
  }
  return a;
}

void DdpgAgent::BeginEpisode(int stream) {
  ou_.at(static_cast<std::size_t>(stream)).Reset();
  pending_.at(static_cast<std::size_t>(stream)).clear();
}

void DdpgAgent::Store(const Pending& first, double reward, bool terminal, const Vector& s_next,
                      double discount) {
  buffer_.Add(first.s, first.a, static_cast<float>(reward), terminal, s_next, static_cast<float>(discount));
}

void DdpgAgent::Observe(const Vector& s, const Vector& a, double r, const Vector& s_next, bool terminal,
                        bool episode_end, int stream) {
  const int n = config_.n_step;
  if (n == 1) {
    buffer_.Add(s, a, static_cast<float>(r), terminal, s_next, static_cast<float>(config_.gamma));
    return;
  }
  std::deque<Pending>& pending = pending_.at(static_cast<std::size_t>(stream));
  pending.push_back({s, a, r});
  // Emits the transition from the oldest pending state: its n-step (or
  // shorter, at the end) discounted reward, bootstrapped from s_next.
  auto emit = [&]() {
    double ret = 0.0, g = 1.0;
    for (const Pending& p : pending) {
      ret += g * p.r;
      g *= config_.gamma;
    }
    Store(pending.front(), ret, terminal, s_next, g);
    pending.pop_front();
  };
  if (terminal || episode_end) {
    while (!pending.empty()) emit();
  } else if (static_cast<int>(pending.size()) == n) {
    emit();
  }
}

UpdateStats DdpgAgent::Train(Rng& rng, int updates) {
  UpdateStats stats;
  if (buffer_.size() < std::max<Eigen::Index>(config_.warmup_steps, config_.batch_size)) return stats;
  for (int i = 0; i < updates; ++i) stats = Update(rng);
  return stats;
}

void DdpgAgent::UpdateCritic(Mlp& critic, Adam& adam, MlpWorkspace& ws, UpdateStats* stats) {
  const Matrix& q = critic.Forward(x_, &ws);
  const auto batch = static_cast<float>(config_.batch_size);
  dq_ = (2.0f / batch) * (q.row(0) - y_.transpose());
  critic.Backward(ws, dq_, &grad_, nullptr);
  if (config_.grad_clip > 0.0) ClipGradNorm(&grad_, static_cast<float>(config_.grad_clip));
  adam.Step(&critic.params(), grad_);
  if (stats != nullptr) {
    stats->critic_loss = (q.row(0) - y_.transpose()).squaredNorm() / batch;
    stats->mean_q = q.mean();
  }
}

const Matrix& DdpgAgent::ActorInput(const Matrix& s, Matrix* buffer) const {
  if (actor_inputs_.empty()) return s;
  *buffer = s(actor_inputs_, Eigen::all);
  return *buffer;
}

void DdpgAgent::AnchorInto(const Eigen::Ref<const Matrix>& x, Matrix* out) const {
  out->resize(x.rows(), x.cols());
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const int from = anchor_[static_cast<std::size_t>(i)];
    if (from < 0) {
      out->row(i).setZero();
    } else {
      out->row(i) = x.row(from);
    }
  }
}

const Matrix& DdpgAgent::PolicyForward(const Mlp& net, const Matrix& x, PolicyPass* pass) const {
  const Matrix& y = net.Forward(x, &pass->ws);
  if (anchor_.empty()) return y;
  AnchorInto(x, &pass->x_anchor);
  pass->u = y - net.Forward(pass->x_anchor, &pass->ws_anchor);
  const auto bound = action_scale_.replicate(1, x.cols()).array();
  pass->mask = (pass->u.array().abs() <= bound).cast<float>();
  pass->u = pass->u.array().max(-bound).min(bound);
  return pass->u;
}

void DdpgAgent::PolicyBackward(const Matrix& d_u, PolicyPass* pass, Vector* grad) const {
  if (anchor_.empty()) {
    actor_.Backward(pass->ws, d_u, grad, nullptr);
    return;
  }
  // u = π(x) − π(x̄) where the clip does not bind: +d at π(x), −d at π(x̄).
  pass->d = d_u.cwiseProduct(pass->mask);
  actor_.Backward(pass->ws, pass->d, grad, nullptr);
  pass->d = -pass->d;
  actor_.Backward(pass->ws_anchor, pass->d, &pass->grad_anchor, nullptr);
  *grad += pass->grad_anchor;
}

UpdateStats DdpgAgent::Update(Rng& rng) {
  UpdateStats stats;
  const int b = config_.batch_size;
  buffer_.Sample(b, rng, &batch_);
  const Vector& inv_scale = inv_action_scale_;

  // Target: y = r + γⁿ(1 − p) Q′(s′, π′(s′)) (TD3: smoothed, min of two).
  const Matrix& s_next_in = ActorInput(batch_.s_next, &actor_in_next_);
  a_next_ = PolicyForward(actor_target_, s_next_in, &pass_target_);
  if (config_.td3 && config_.target_noise > 0.0) {
    noise_.resize(action_size_, b);
    const double clip = config_.target_noise_clip;
    for (int j = 0; j < b; ++j) {
      for (int i = 0; i < action_size_; ++i) {
        const double n = std::clamp(config_.target_noise * rng.Normal(), -clip, clip);
        noise_(i, j) = static_cast<float>(n) * action_scale_(i);
      }
    }
    a_next_ += noise_;
    a_next_ = a_next_.cwiseMax(-action_scale_.replicate(1, b)).cwiseMin(action_scale_.replicate(1, b));
  }
  x_next_.resize(state_size_ + action_size_, b);
  x_next_.topRows(state_size_) = batch_.s_next;
  x_next_.bottomRows(action_size_) = inv_scale.asDiagonal() * a_next_;
  const Matrix& q1_next = critic1_target_.Forward(x_next_, &ws_target1_);
  if (config_.td3) {
    const Matrix& q2_next = critic2_target_.Forward(x_next_, &ws_target2_);
    y_ = batch_.r + batch_.not_terminal_discount.cwiseProduct(q1_next.row(0).cwiseMin(q2_next.row(0)).transpose());
  } else {
    y_ = batch_.r + batch_.not_terminal_discount.cwiseProduct(q1_next.row(0).transpose());
  }

  // Critic(s): regress Q(s, a) on y.
  x_.resize(state_size_ + action_size_, b);
  x_.topRows(state_size_) = batch_.s;
  x_.bottomRows(action_size_) = inv_scale.asDiagonal() * batch_.a;
  UpdateCritic(critic1_, critic1_adam_, ws_critic_, &stats);
  if (config_.td3) UpdateCritic(critic2_, critic2_adam_, ws_critic2_, nullptr);
  ++updates_;

  // Actor and targets: every update for DDPG, every policy_delay for TD3.
  if (config_.td3 && updates_ % config_.policy_delay != 0) return stats;
  const Matrix& a_pi = PolicyForward(actor_, ActorInput(batch_.s, &actor_in_), &pass_actor_);
  x_actor_.resize(state_size_ + action_size_, b);
  x_actor_.topRows(state_size_) = batch_.s;
  x_actor_.bottomRows(action_size_) = inv_scale.asDiagonal() * a_pi;
  critic1_.Forward(x_actor_, &ws_critic_actor_);
  // Ascend mean Q: dL/dQ = −1/B, back to the action input, through the
  // 1/scale of the critic's input, into the actor.
  dq_.setConstant(1, b, -1.0f / static_cast<float>(b));
  critic1_.Backward(ws_critic_actor_, dq_, nullptr, &dx_, state_size_);
  d_action_ = inv_scale.asDiagonal() * dx_;
  if (config_.smoothness > 0.0) {
    // + λ/B Σ ‖(π(s) − π(s′))/scale‖²: its gradient is +g at π(s) and −g at
    // π(s′), g = 2λ/B (π(s) − π(s′))/scale².
    const Matrix& a_pi_next = PolicyForward(actor_, s_next_in, &pass_next_);
    const auto k = static_cast<float>(2.0 * config_.smoothness / b);
    smooth_diff_ = (k * inv_scale.cwiseAbs2()).asDiagonal() * (a_pi - a_pi_next);
    d_action_ += smooth_diff_;
    smooth_diff_ = -smooth_diff_;
    PolicyBackward(smooth_diff_, &pass_next_, &grad_next_);
    PolicyBackward(d_action_, &pass_actor_, &grad_);
    grad_ += grad_next_;
  } else {
    PolicyBackward(d_action_, &pass_actor_, &grad_);
  }
  if (config_.grad_clip > 0.0) ClipGradNorm(&grad_, static_cast<float>(config_.grad_clip));
  actor_adam_.Step(&actor_.params(), grad_);
  stats.actor_updated = true;

  const auto rho = static_cast<float>(config_.rho);
  actor_target_.SoftUpdateFrom(actor_, rho);
  critic1_target_.SoftUpdateFrom(critic1_, rho);
  if (config_.td3) critic2_target_.SoftUpdateFrom(critic2_, rho);
  return stats;
}

}  // namespace armtwin::agent
