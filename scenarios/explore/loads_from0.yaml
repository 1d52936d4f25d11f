# scenarios/training_loads.yaml from the first step and a third larger: a
# piecewise-constant tip torque about world x and y, each component uniform
# in [-0.4, 0.4] N*m, held 1 s, fresh every episode. Every episode then
# starts under a load, as the arm must when it is handed a payload at rest.
disturbances:
  - id: training_loads
    kind: ee_wrench
    shape: random_hold
    values: [0, 0, 0, 0.4, 0.4, 0]   # force (N) then torque (N*m), world frame
    hold_steps: 100
    start_step: 0
    seed: 1
