# The training config of fuzz_checkpoint's trainer and of its seeds: tiny
# networks and buffers, so that a checkpoint is a few tens of kB. The seeds
# in fuzz/corpus/checkpoint/ were written by
#   agent_service train --in-process --config fuzz/checkpoint.yaml --out DIR
# (DIR/checkpoint.ckpt with its replay buffers, DIR/policy.ckpt without).
seed: 5
checkpoint_every: 1
task:
  action_scale: [0.2, 0.6, 0.12]
pair1: &pair {hidden: [8, 8], gamma: 0.9, actor_lr: 1.0e-4, critic_lr: 1.0e-3, batch_size: 16, buffer_size: 400, warmup_steps: 20, noise: gaussian, noise_sigma: 0.05}
pair2: *pair
stage1: {trajectory: circle2d, threshold: 0.0001, max_episodes: 1, points: 100}
stage2: {trajectory: helix3d, threshold: 0.0001, max_episodes: 1, points: 100}
