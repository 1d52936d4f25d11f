# scenarios/training_loads.yaml with larger loads: each tip torque
# component about world x and y uniform in [-0.5, 0.5] N*m (up to about
# 0.7 N*m about a pitch axis), from the first step, held 1 s.
disturbances:
  - id: training_loads
    kind: ee_wrench
    shape: random_hold
    values: [0, 0, 0, 0.5, 0.5, 0]   # force (N) then torque (N*m), world frame
    hold_steps: 100
    start_step: 0
    seed: 1
