# Fig. 8 of the paper: a constant 0.5 N*m torque on the end effector for the
# whole episode, about the world's +y axis (see fig7_impulse.yaml).
disturbances:
  - id: fig8_constant
    kind: ee_wrench
    shape: constant
    values: [0, 0, 0, 0, 0.5, 0]   # force (N) then torque (N*m), world frame
    start_step: 0                  # no end_step: to the end of every episode
