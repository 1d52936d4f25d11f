# Exploration (the load envelope, docs/envelope.md): scenarios/explore/
# all_channels.yaml's loads nearer the envelope's bounds and faster: a tip
# wrench (force components within +-1.2 N, torque components within
# +-0.4 N*m, held 0.5 s) and joint torques (each within +-0.35 N*m, held
# 0.7 s), on every channel from the first step, fresh every episode. The
# envelope itself reaches 1.5 N, 0.5 N*m and 0.4 N*m, with holds of 20 steps
# or more, sines and impulses; all_channels stops at about half of that.
# Seeds 13 and 14 are training's own; the envelope suite draws with 1000
# (held out) and development looks at 7.
disturbances:
  - id: tip_wrench
    kind: ee_wrench
    shape: random_hold
    values: [1.2, 1.2, 1.2, 0.4, 0.4, 0.4]
    hold_steps: 50
    start_step: 0
    seed: 13
  - id: joint_load
    kind: joint_torque
    shape: random_hold
    values: [0.35, 0.35, 0.35, 0, 0, 0]
    hold_steps: 70
    start_step: 0
    seed: 14
