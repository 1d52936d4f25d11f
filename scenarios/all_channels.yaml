# The default's training loads (configs/default.yaml, docs/envelope.md): on
# every channel at once, piecewise constant and random, from the first
# step, fresh every episode: a tip wrench (force components within
# +-0.8 N, torque components within +-0.3 N*m, held 1 s) and joint torques
# (each within +-0.25 N*m, held 1.5 s). Unlike scenarios/training_loads.yaml
# they load the base axis too: a torque about z, a sideways push, joint 1.
# Seeds 11 and 12 are training's own; the envelope suite draws with 1000.
disturbances:
  - id: tip_wrench
    kind: ee_wrench
    shape: random_hold
    values: [0.8, 0.8, 0.8, 0.3, 0.3, 0.3]
    hold_steps: 100
    start_step: 0
    seed: 11
  - id: joint_load
    kind: joint_torque
    shape: random_hold
    values: [0.25, 0.25, 0.25, 0, 0, 0]
    hold_steps: 150
    start_step: 0
    seed: 12
