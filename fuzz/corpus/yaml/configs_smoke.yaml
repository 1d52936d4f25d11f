# A few short episodes: for the integration tests and smoke runs, not for
# results (trajectories of 200 points, one or two episodes a stage).
seed: 3
checkpoint_every: 1
task:
  action_scale: [0.2, 0.6, 0.12]
  observation: {error_scale: 0.01, rate_scale: 0.1, integral_scale: 0.01, integral_limit: 0.05, desired: true}
pair1: &pair {gamma: 0.9, actor_lr: 1.0e-4, critic_lr: 1.0e-3, batch_size: 64, buffer_size: 20000, warmup_steps: 100, noise: gaussian, noise_sigma: 0.05}
pair2: *pair
stage1: {trajectory: circle2d, threshold: 0.0001, max_episodes: 2, points: 200}
stage2: {trajectory: helix3d, threshold: 0.0001, max_episodes: 2, points: 800}
