# configs/paper.yaml (Table II exactly) with room for more episodes: its 300 + 600
# end within 15k env steps, since the untrained arm falls out of its velocity
# limit in about 20 steps an episode. Run on a wall-clock budget:
#   timeout -s INT 600 build/bin/agent_service train --config configs/explore/paper_long.yaml --in-process --out runs/paper_long
seed: 1
mode: sequential
checkpoint_every: 5
task:
  action_scale: [2.0, 2.0, 2.0]      # N*m: the twin's tau_max
  observation: {error_scale: 1.0, rate_scale: 1.0, integral_scale: 1.0, desired: false}
pair1: &pair
  hidden: [64, 64]
  gamma: 0.6
  critic_lr: 1.0e-4
  actor_lr: 1.0e-6
  rho: 0.01
  batch_size: 64
  buffer_size: 1000000
  warmup_steps: 1000
  noise: ou
  noise_sigma: 0.1
pair2: *pair
stage1: {trajectory: circle2d, threshold: 0.01, max_episodes: 20000}
stage2: {trajectory: helix3d, threshold: 0.001, max_episodes: 20000}
