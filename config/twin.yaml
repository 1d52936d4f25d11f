# The arm twin's parameters, every key at its default (tests/sim/arm_model_test
# checks that this file parses to exactly the defaults). Copy it, change what
# you need, and pass it with --config. Absent keys keep their defaults;
# unknown keys are errors. SI units.

arm:
  # Table I of the paper: links 1..3 are solid cylinders, centre of mass at
  # the centroid.
  link_length: [0.04, 0.17, 0.132]     # m
  link_mass: [0.1, 0.17, 0.1]          # kg
  link_radius: [0.039, 0.02, 0.02]     # m
  gravity: 9.8                         # m/s^2, along -z
  # Actuator limit tau_max per joint (assumption A4); commands saturate.
  torque_limit: [2.0, 2.0, 2.0]        # N*m
  # Joint limits, reported by the twin (JointLimitViolation), not hard stops.
  position_min: [-7.0, -3.14159, -2.9] # rad
  position_max: [7.0, 3.14159, 2.9]    # rad
  velocity_limit: [20.0, 20.0, 20.0]   # rad/s
  # Larger disturbance components are rejected as absurd input.
  max_disturbance: 50.0                # N*m (torques), N (forces)
  # A twin that has drifted from the real arm:
  viscous_friction: [0.0, 0.0, 0.0]    # N*m*s/rad, tau_f = -b * qd
  mass_scale: [1.0, 1.0, 1.0]          # scales mass and inertia per link

twin:
  control_period: 0.01                 # s, one trajectory point a period
  ode_step: 0.00025                    # s, must divide control_period
  # s each command acts late (0 to two control periods, a multiple of ode_step)
  command_delay: 0.0
  # The arm starts at rest, held against gravity and the loads acting at
  # step 0 until the first command acts (the reset's applied_torque); false:
  # no torque before the first command.
  start_held: true
  # Realtime mode (twin_service --mode realtime): how the process keeps
  # time. The first three are asked of Linux at start-up, and the log says
  # what was granted and what refused (docs/deploy.md).
  realtime:
    priority: 0                        # SCHED_FIFO priority 1-99; 0: the normal scheduler
    lock_memory: false                 # mlockall: no page fault stalls a period
    cpu: -1                            # pin the process to this CPU; -1: any
    wake_ahead: 0.00015                # s, spun before each deadline instead of slept
    command_deadline: 0.5              # fraction of the period after a state is written by
                                       # which its command must arrive, else the period is stale
