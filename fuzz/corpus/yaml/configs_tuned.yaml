# The tuned agent: the paper's Algorithm 1, rewards (7)/(8) and
# 2 x 64 networks, with the changes that made it learn, each named here and
# measured in docs/results.md ("Training cost"):
#   build/bin/agent_service train --config configs/tuned.yaml --in-process --out runs/tuned
#   (or, over DDS: build/bin/twin_service --twin arm0 & then drop --in-process)
seed: 1
mode: sequential
checkpoint_every: 50
task:
  # tau bounds per joint, N*m (yaw, shoulder, elbow). Holding the arm up
  # takes about 0.37 and 0.065 N*m at joints 2 and 3; the yaw needs only
  # thousandths (base inertia a few 1e-3 kg*m^2): at the twin's 2 N*m,
  # exploration alone spins the base away.
  action_scale: [0.02, 0.6, 0.12]
  # Training episodes end as the owning pair's terminal state once a joint
  # is this far from the reference, rad: the yaw at 0.1, the pitch joints
  # at 0.4, where r1's clip makes every error look alike anyway.
  termination_error: [0.1, 0.4, 0.4]
  # symlog(e / 3 mrad): fine resolution at the sub-millimetre errors that
  # matter, bounded inputs after a fall; s1 gets the reference's sin/cos and
  # rates (feed-forward: the gravity torque of the pose), not in the paper.
  # Pair 2 (the yaw) keeps the paper's s2: with the pitch joints' features
  # it learned a torque that followed the circle's phase, 2 mm of yaw error.
  observation: {error_scale: 0.003, rate_scale: 0.03, integral_scale: 0.003, integral_limit: 0.05,
                desired: true, desired_pair2: false, transform: symlog}
# Both pairs: TD3 (twin critics, delayed actor, target smoothing), 3-step
# returns, 2000 uniformly random steps before the policy acts, a slow actor
# (fast ones saturate their tanh and stay there), gamma 0.9 (Table II's 0.6
# sees 2.5 periods ahead; a correction takes ten), and rewards scaled so
# that Q stays of order 1-100 (Adam moves a weight by about its learning
# rate a step).
pair1: {gamma: 0.9, actor_lr: 3.0e-5, critic_lr: 1.0e-3, rho: 0.005, batch_size: 100, buffer_size: 300000,
        warmup_steps: 500, noise: gaussian, noise_sigma: 0.1, td3: true, policy_delay: 2, n_step: 3,
        random_steps: 2000, reward_scale: 0.1}
pair2: {gamma: 0.9, actor_lr: 1.0e-5, critic_lr: 1.0e-3, rho: 0.005, batch_size: 100, buffer_size: 300000,
        warmup_steps: 500, noise: gaussian, noise_sigma: 0.1, td3: true, policy_delay: 2, n_step: 3,
        random_steps: 2000, reward_scale: 0.01}
stage1: {trajectory: circle2d, threshold: 0.01, max_episodes: 2000}
# Stage 2's threshold judges the policy alone (no exploration noise), every
# 10th episode.
stage2: {trajectory: helix3d, threshold: 0.001, max_episodes: 500, evaluate_every: 10}
