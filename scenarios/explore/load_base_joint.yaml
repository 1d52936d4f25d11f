# One constant load from step 0 (docs/envelope.md, "Where the policies stand").
disturbances:
  - {id: base, kind: joint_torque, shape: constant, values: [0.065, 0.07, 0.01, 0, 0, 0], start_step: 0}
