# scenarios/training_loads.yaml with bounds of +-0.5 N*m (docs/results.md, "Training under loads").
disturbances:
  - id: training_loads
    kind: ee_wrench
    shape: random_hold
    values: [0, 0, 0, 0.5, 0.5, 0]   # force (N) then torque (N*m), world frame
    hold_steps: 100
    start_step: 100
    seed: 1
