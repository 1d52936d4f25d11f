# Loads of +-0.8 N*m from step 0 (docs/results.md, "Training under loads").
disturbances:
  - id: training_loads
    kind: ee_wrench
    shape: random_hold
    values: [0, 0, 0, 0.8, 0.8, 0]   # force (N) then torque (N*m), world frame
    hold_steps: 100
    seed: 1
