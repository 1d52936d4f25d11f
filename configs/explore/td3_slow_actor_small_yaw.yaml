# An exploration step towards configs/tuned.yaml: td3_slow_actor.yaml with the yaw pair bounded at
# 0.03 N*m and 150 stage-2 episodes. Stage 1 is the same run as there.
#   build/bin/agent_service train --config configs/explore/td3_slow_actor_small_yaw.yaml --in-process --out runs/small_yaw
seed: 1
checkpoint_every: 50
task:
  action_scale: [0.03, 0.6, 0.12]
  observation: {error_scale: 0.01, rate_scale: 0.1, integral_scale: 0.01, integral_limit: 0.05, desired: true}
pair1: &pair {gamma: 0.9, actor_lr: 1.0e-5, critic_lr: 1.0e-3, rho: 0.005, batch_size: 100, buffer_size: 300000, warmup_steps: 500, noise: gaussian, noise_sigma: 0.1, td3: true, policy_delay: 2}
pair2: *pair
stage1: {trajectory: circle2d, threshold: 0.01, max_episodes: 400}
stage2: {trajectory: helix3d, threshold: 0.001, max_episodes: 150}
