# Wider training loads: a slow piecewise-constant tip torque about world x
# and y (each component uniform in [-0.6, 0.6] N*m, held 1 s) and a fast one
# (each component within [-0.4, 0.4] N*m, held 0.25 s), both from step 0,
# fresh every episode: holds, steps and pulses up to 1 N*m.
disturbances:
  - id: slow_loads
    kind: ee_wrench
    shape: random_hold
    values: [0, 0, 0, 0.6, 0.6, 0]
    hold_steps: 100
    start_step: 0
    seed: 1
  - id: fast_loads
    kind: ee_wrench
    shape: random_hold
    values: [0, 0, 0, 0.4, 0.4, 0]
    hold_steps: 25
    start_step: 0
    seed: 2
