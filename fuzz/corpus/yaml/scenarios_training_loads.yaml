# Training disturbances for configs/default.yaml (scripts/run.sh publishes
# them with disturbance_service): a torque on the end effector about the
# world's x and y axes, piecewise constant, each component uniform in
# [-0.4, 0.4] N*m and redrawn every 100 steps (1 s), from the first step, a
# fresh sequence every episode. Every episode starts under a load, as an
# arm must when it is handed a payload at rest, and then meets steps, holds
# and reversals of every size up to about 1.1 N*m at a joint: not the
# suite's Fig. 7 and Fig. 8 cases, which stay for evaluation. (The loads of
# configs/robust.yaml, from step 100 and within 0.3 N*m, are
# scenarios/explore/training_loads_from100.yaml.)
disturbances:
  - id: training_loads
    kind: ee_wrench
    shape: random_hold
    values: [0, 0, 0, 0.4, 0.4, 0]   # force (N) then torque (N*m), world frame
    hold_steps: 100
    start_step: 0
    seed: 1
