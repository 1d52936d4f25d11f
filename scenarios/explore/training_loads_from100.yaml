# The training loads of configs/robust.yaml and of the defaults before the
# anchored actors (scenarios/training_loads.yaml until then): a torque on
# the end effector about the world's x and y axes, piecewise constant, each
# component uniform in [-0.3, 0.3] N*m and redrawn every 100 steps (1 s),
# from step 100 (once the arm has caught the reference), a fresh sequence
# every episode. Steps, holds and reversals of every size up to about 0.85
# N*m at a joint: not the suite's Fig. 7 and Fig. 8 cases, which stay for
# evaluation.
disturbances:
  - id: training_loads
    kind: ee_wrench
    shape: random_hold
    values: [0, 0, 0, 0.3, 0.3, 0]   # force (N) then torque (N*m), world frame
    hold_steps: 100
    start_step: 100
    seed: 1
