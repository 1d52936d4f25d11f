# Training disturbances (scripts/run.sh publishes them with
# disturbance_service while configs/robust.yaml trains): a torque on the end
# effector about the world's x and y axes, piecewise constant, each
# component uniform in [-0.8, 0.8] N*m and redrawn every 100 steps (1 s),
# a fresh sequence every episode. Steps, holds and reversals of every size
# up to the twin's limits, not the evaluation's Fig. 7 and Fig. 8 cases.
disturbances:
  - id: training_loads
    kind: ee_wrench
    shape: random_hold
    values: [0, 0, 0, 0.8, 0.8, 0]   # force (N) then torque (N*m), world frame
    hold_steps: 100
    seed: 1
