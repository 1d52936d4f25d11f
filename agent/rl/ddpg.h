#pragma once

/// @file
/// One actor–critic pair trained by DDPG (Lillicrap et al.; the paper's
/// Section II.B and Algorithm 1), with TD3 (Fujimoto et al.: twin critics,
/// delayed actor, target policy smoothing) and n-step returns as options of
/// the same code.
///
///   critic:  y = r + γⁿ(1 − p) Q′(s′, π′(s′)),  minimise mean (Q(s, a) − y)²
///   actor:   ascend mean Q(s, π(s)) along ∇ₐQ · ∇φπ
///   targets: φ′ ← ρφ + (1 − ρ)φ′
///
/// An episode ended by its time limit is not terminal (p = 0): its last
/// transition bootstraps. The critic sees the action divided by the action
/// scale (in [−1, 1]); the actor outputs physical torques, scale ∘ tanh.

#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "agent/rl/adam.h"
#include "agent/rl/mlp.h"
#include "agent/rl/noise.h"
#include "agent/rl/replay_buffer.h"
#include "agent/rl/rng.h"
#include "agent/rl/types.h"
#include "util/schema.h"

namespace armtwin::agent {

/// Exploration noise: Ornstein–Uhlenbeck (DDPG's) or independent Gaussian.
enum class NoiseKind { kOu, kGaussian };
/// Their words in configs: "ou", "gaussian".
constexpr std::array<util::EnumName<NoiseKind>, 2> Names(NoiseKind) {
  return {{{NoiseKind::kOu, "ou"}, {NoiseKind::kGaussian, "gaussian"}}};
}

/// Hyperparameters of one pair. Defaults are Table II of the paper where it
/// gives them (γ, learning rates, ρ, 2 × 64); the rest are DDPG's usual.
struct DdpgConfig {
  /// Hidden layer widths of actor and critic (Table II: 2 × 64).
  std::vector<int> hidden{64, 64};
  /// Discount γ (Table II: 0.6).
  double gamma = 0.6;
  /// Learning rates (Table II: actor 1e-6, critic 1e-4).
  double actor_lr = 1e-6;
  double critic_lr = 1e-4;
  /// Target update factor ρ (Table II: 0.01).
  double rho = 0.01;
  /// Minibatch size.
  int batch_size = 64;
  /// Replay capacity in transitions.
  int buffer_size = 1000000;
  /// Transitions stored before the first update.
  int warmup_steps = 1000;
  /// While the buffer holds fewer transitions than this, exploring actions
  /// are uniform over the whole action box instead of the policy plus noise
  /// (TD3's start steps): the critic sees what large torques do, e.g. that
  /// holding the arm up takes most of joint 2's bound, which noise of 10 %
  /// around an untrained policy near zero never shows it. 0: none.
  int random_steps = 0;
  /// Gradient updates per environment step, a fraction allowed: 0.5 runs
  /// one update every other step. With N twins in lockstep, each lockstep
  /// step (N env steps) runs N times this many (UpdatesDue), so the updates
  /// per transition collected stay the same however many twins gather them.
  double updates_per_step = 1.0;
  /// Gradient-norm clip (0: none).
  double grad_clip = 0.0;
  /// Exploration: ou (Ornstein–Uhlenbeck, DDPG's) or gaussian.
  NoiseKind noise = NoiseKind::kOu;
  /// Exploration: the noise's standard deviation (for OU, its stationary
  /// one) as a fraction of the action scale.
  double noise_sigma = 0.1;
  /// OU mean reversion θ per control step, in (0, 1]: x ← x + θ(0 − x) + σN.
  double ou_theta = 0.15;
  /// TD3 instead of DDPG.
  bool td3 = false;
  /// TD3: actor and targets updated every `policy_delay` critic updates.
  int policy_delay = 2;
  /// TD3 target smoothing noise σ and clip, fractions of the action scale.
  double target_noise = 0.2;
  double target_noise_clip = 0.5;
  /// n-step returns (1: the paper's one-step target).
  int n_step = 1;
  /// Temporal smoothness λ of the actor (CAPS: Mysore et al., "Regularizing
  /// action policies for smooth control with reinforcement learning",
  /// 2021): the actor minimises −Q(s, π(s)) + λ·‖(π(s) − π(s′))/scale‖²
  /// over the batch, s′ the transition's next state (n steps on). A policy
  /// that alternates its torque from one period to the next pays for it in
  /// its own loss, where a reward charge reaches it only through the
  /// critic. 0: off (the paper's actor loss).
  double smoothness = 0.0;
  /// Anchored actor: the pair's output is π(s) − π(s̄), clipped to ±scale,
  /// where s̄ is s with the pair's tracking errors taken away (the task says
  /// how: errors, error rates and integrals to zero, measured accelerations
  /// to the reference's). On the reference the output is exactly zero, and
  /// a learned offset that is the same with and without an error cancels,
  /// so the policy cannot settle at an error where π happens to cross zero:
  /// the structure of a PID's or a time-delay controller's correction,
  /// which is zero at zero error, with no model in it. false: π(s).
  bool anchor = false;
  /// The learner sees reward × reward_scale (the trainer applies it). Adam
  /// moves a weight by about the learning rate a step, so a critic whose
  /// targets are in the thousands (r2's unclipped position term and its
  /// terminal penalty) takes that many more updates to reach them; scaling
  /// keeps Q of order 1–100. 1: the paper's rewards as they are.
  double reward_scale = 1.0;

  /// The keys of a `pair1:`/`pair2:` section and their checks
  /// (util/schema.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    using util::Range;
    // Bounded so that no config (a checkpoint's included) can ask for more
    // memory than a machine has: a network of 8 layers of 4096 at most, a
    // buffer of 4 M transitions (about 1 GB at 30 floats a state).
    a->Visit("hidden", &hidden,
             util::Rule<std::vector<int>>{"1 to 8 widths, each in [1, 4096]", [](const std::vector<int>& h) {
               return !h.empty() && h.size() <= 8 &&
                      std::all_of(h.begin(), h.end(), [](int n) { return n > 0 && n <= 4096; });
             }});
    a->Visit("gamma", &gamma, Range::ClosedOpen(0.0, 1.0));
    a->Visit("actor_lr", &actor_lr, Range::Above(0.0));
    a->Visit("critic_lr", &critic_lr, Range::Above(0.0));
    a->Visit("rho", &rho, Range::OpenClosed(0.0, 1.0));
    a->Visit("batch_size", &batch_size, Range::OpenClosed(0.0, 65536.0));
    a->Visit("buffer_size", &buffer_size,
             Range::Closed(batch_size, 4e6).Says("in [batch_size, 4000000]"));
    a->Visit("warmup_steps", &warmup_steps, Range::AtLeast(0.0));
    a->Visit("random_steps", &random_steps, Range::AtLeast(0.0));
    a->Visit("updates_per_step", &updates_per_step, Range::Closed(0.0, 100.0));
    a->Visit("grad_clip", &grad_clip, Range::AtLeast(0.0));
    a->Visit("noise", &noise);
    a->Visit("noise_sigma", &noise_sigma, Range::AtLeast(0.0));
    a->Visit("ou_theta", &ou_theta, Range::OpenClosed(0.0, 1.0));
    a->Visit("td3", &td3);
    a->Visit("policy_delay", &policy_delay, Range::AtLeast(1.0));
    a->Visit("target_noise", &target_noise, Range::AtLeast(0.0));
    a->Visit("target_noise_clip", &target_noise_clip, Range::AtLeast(0.0));
    a->Visit("n_step", &n_step, Range::Closed(1.0, 100.0));
    a->Visit("smoothness", &smoothness, Range::AtLeast(0.0));
    a->Visit("anchor", &anchor);
    a->Visit("reward_scale", &reward_scale, Range::Above(0.0));
  }
};

/// Throws std::invalid_argument naming the key (prefix + ".gamma", ...).
void Validate(const DdpgConfig& config, const std::string& prefix);

/// The gradient updates due when a run's env steps go from `steps_before`
/// to `steps_after`, at `updates_per_step` per env step: ⌊after·x⌋ −
/// ⌊before·x⌋, so a fraction spreads evenly and the count depends only on
/// the steps (a resumed run continues the same sequence).
int UpdatesDue(double updates_per_step, std::int64_t steps_before, std::int64_t steps_after);

/// Figures of the last update, for logs.
struct UpdateStats {
  float critic_loss = 0.0f;
  float mean_q = 0.0f;
  bool actor_updated = false;
};

/// One actor–critic pair with its replay buffer, optimisers and noise.
class DdpgAgent {
 public:
  /// @param action_scale the actor's output bound per action (N·m). (dim action_size)
  /// @param actor_inputs the rows of the state the actor sees, in order,
  ///   each in [0, state_size); empty: all of them. The critics always see
  ///   the whole state (an asymmetric actor–critic).
  /// @param anchor with config.anchor, how the anchor state s̄ is made of the
  ///   actor's input x: one entry per input row i, x̄_i = x_{anchor[i]}, or
  ///   0 where anchor[i] is −1 (TrackingTask::actor_anchor).
  /// @throws std::invalid_argument if a row is out of range, or config.anchor
  ///   is set and `anchor` does not have one entry per actor input.
  DdpgAgent(int state_size, int action_size, const Vector& action_scale, const DdpgConfig& config,
            Rng& rng, std::vector<int> actor_inputs = {}, std::vector<int> anchor = {});

  /// π(s) (anchored: π(s) − π(s̄)), with exploration noise added when
  /// `explore`, clipped to ±scale. `stream` is the episode the action is
  /// for (0 … streams() − 1): each has its own exploration noise.
  Vector Act(const Vector& s, bool explore, Rng& rng, int stream = 0);

  /// Episodes that run at once (one per twin of a vectorised training),
  /// each a stream with its own exploration noise and n-step queue; 1
  /// unless set. Resets them all.
  void SetStreams(int streams);
  int streams() const { return static_cast<int>(ou_.size()); }

  /// Starts an episode on `stream`: resets its exploration noise and its
  /// n-step queue.
  void BeginEpisode(int stream = 0);

  /// Records a transition of `stream`'s episode. `terminal`: the episode
  /// failed here (p = 1); `episode_end`: the last transition of the episode
  /// (flushes the stream's n-step queue, bootstrapping unless terminal).
  void Observe(const Vector& s, const Vector& a, double r, const Vector& s_next, bool terminal,
               bool episode_end, int stream = 0);

  /// Runs `updates` updates once the buffer holds warmup_steps transitions
  /// (and at least a batch), none before. @return the last update's stats.
  UpdateStats Train(Rng& rng, int updates);

  /// One update of the critic(s), and of the actor and targets when due.
  UpdateStats Update(Rng& rng);

  const DdpgConfig& config() const { return config_; }
  const Vector& action_scale() const { return action_scale_; }
  std::int64_t updates() const { return updates_; }

  /// The networks, optimisers, buffer and noise, for checkpoints and tests.
  Mlp& actor() { return actor_; }
  Mlp& actor_target() { return actor_target_; }
  Mlp& critic(int i) { return i == 0 ? critic1_ : critic2_; }
  Mlp& critic_target(int i) { return i == 0 ? critic1_target_ : critic2_target_; }
  Adam& actor_optimizer() { return actor_adam_; }
  Adam& critic_optimizer(int i) { return i == 0 ? critic1_adam_ : critic2_adam_; }
  ReplayBuffer& buffer() { return buffer_; }
  /// Stream 0's Ornstein–Uhlenbeck state.
  OrnsteinUhlenbeckNoise& ou_noise() { return ou_.front(); }
  void set_updates(std::int64_t n) { updates_ = n; }

 private:
  struct Pending {
    Vector s, a;
    double r;
  };
  void Store(const Pending& first, double reward, bool terminal, const Vector& s_next, double discount);
  void UpdateCritic(Mlp& critic, Adam& adam, MlpWorkspace& ws, UpdateStats* stats);
  // The actor's input of a batch of states: `s` itself, or its actor rows
  // gathered into `buffer`.
  const Matrix& ActorInput(const Matrix& s, Matrix* buffer) const;
  // One batched pass of the policy through `net` (the actor or its target):
  // π(x), or anchored clip(π(x) − π(x̄)) with the mask of the entries the
  // clip left alone.
  struct PolicyPass {
    MlpWorkspace ws, ws_anchor;
    Matrix x_anchor, u, mask, d;
    Vector grad_anchor;
  };
  const Matrix& PolicyForward(const Mlp& net, const Matrix& x, PolicyPass* pass) const;
  // ∂L/∂params of the last PolicyForward on `pass` (of the actor) given
  // ∂L/∂u, into `grad` (overwritten).
  void PolicyBackward(const Matrix& d_u, PolicyPass* pass, Vector* grad) const;
  // x̄ of a batch (or one) of actor inputs.
  void AnchorInto(const Eigen::Ref<const Matrix>& x, Matrix* out) const;

  DdpgConfig config_;
  Vector action_scale_;
  Vector inv_action_scale_;  // 1 / action_scale_, kept so that Update does not allocate it
  int state_size_, action_size_;
  std::vector<int> actor_inputs_;
  std::vector<int> anchor_;  // empty unless config_.anchor
  Mlp actor_, actor_target_, critic1_, critic1_target_, critic2_, critic2_target_;
  Adam actor_adam_, critic1_adam_, critic2_adam_;
  ReplayBuffer buffer_;
  // One per stream (SetStreams).
  std::vector<OrnsteinUhlenbeckNoise> ou_;
  GaussianNoise gaussian_;
  std::vector<std::deque<Pending>> pending_;
  std::int64_t updates_ = 0;

  // Preallocated work: batch, inputs, targets, gradients, workspaces.
  ReplayBuffer::Batch batch_;
  Matrix x_next_, x_, x_actor_, a_next_, d_action_, dx_, noise_, actor_in_, actor_in_next_, smooth_diff_;
  Vector y_, grad_, grad_next_;
  Matrix dq_;
  MlpWorkspace ws_critic_, ws_critic2_, ws_target1_, ws_target2_, ws_critic_actor_;
  PolicyPass pass_actor_, pass_target_, pass_next_;
};

}  // namespace armtwin::agent
