# The transport benchmark's training (scripts/bench-transport.sh): the tuned
# learner's settings on a fixed budget, 200 stage-1 episodes of circle2d and
# 4 of helix3d, thresholds out of reach so both stages run to their limits.
seed: 1
checkpoint_every: 1000
task:
  action_scale: [0.02, 0.6, 0.12]
  termination_error: [0.1, 0, 0]
  observation: {error_scale: 0.01, rate_scale: 0.1, integral_scale: 0.01, integral_limit: 0.05, desired: true, clip: 10}
pair1: {gamma: 0.9, actor_lr: 1.0e-5, critic_lr: 1.0e-3, rho: 0.005, batch_size: 100, buffer_size: 100000, warmup_steps: 500, noise: gaussian, noise_sigma: 0.1, td3: true, policy_delay: 2}
pair2: {gamma: 0.9, actor_lr: 1.0e-5, critic_lr: 1.0e-3, rho: 0.005, batch_size: 100, buffer_size: 100000, warmup_steps: 500, noise: gaussian, noise_sigma: 0.1, td3: true, policy_delay: 2, reward_scale: 0.01}
stage1: {trajectory: circle2d, threshold: 1.0e-9, max_episodes: 200}
stage2: {trajectory: helix3d, threshold: 1.0e-9, max_episodes: 4}
