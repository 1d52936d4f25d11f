# One constant load from step 0 (docs/envelope.md, "Where the policies stand").
disturbances:
  - {id: tz, kind: ee_wrench, shape: constant, values: [0, 0, 0, 0, 0, 0.2], start_step: 0}
