# One constant load from step 0 (docs/envelope.md, "Where the policies stand").
disturbances:
  - {id: fz, kind: ee_wrench, shape: constant, values: [0, 0, -1.0, 0, 0, 0], start_step: 0}
