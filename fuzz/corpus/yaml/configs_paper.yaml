# The paper's agent, exactly Table II: discount 0.6, critic learning rate
# 1e-4, actor learning rate 1e-6, target factor rho 0.01, actor and critic
# with 2 hidden layers of 64 units; the paper's states s1 = [e2, e3, de2,
# de3, int e2, int e3] and s2 = [e1, de1, int e1] in raw units, rewards (7)
# and (8). Where the paper is silent (minibatch, replay size, exploration,
# the reward constants, tau_max) the values are DDPG's usual ones and the
# defaults documented in agent/rl/ddpg.h and agent/task/tracking_task.h.
#   build/bin/agent_service train --config configs/paper.yaml --out runs/paper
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
stage1: {trajectory: circle2d, threshold: 0.01, max_episodes: 300}
stage2: {trajectory: helix3d, threshold: 0.001, max_episodes: 600}
