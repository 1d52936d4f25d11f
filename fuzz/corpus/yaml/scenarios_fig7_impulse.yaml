# Fig. 7 of the paper: a 1 N*m torque on the end effector from trajectory
# point 500 to 550, during the first base rotation of helix3d. The paper
# does not say which way it acts; here it is about the world's +y axis, the
# pitch axis of joints 2 and 3 at theta1 = 0 (at point 500 of helix3d the
# base has turned 45 degrees, so joints 2 and 3 each feel -cos(45deg) N*m).
disturbances:
  - id: fig7_impulse
    kind: ee_wrench
    shape: impulse
    values: [0, 0, 0, 0, 1.0, 0]   # force (N) then torque (N*m), world frame
    start_step: 500
    end_step: 550                  # [500, 550): 50 points
