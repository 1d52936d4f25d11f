# The default agent. scripts/run.sh trains it over DDS under the loads of
# scenarios/all_channels.yaml, published by disturbance_service: random tip
# forces and torques on every axis and joint torques, from the first step
# (docs/envelope.md). What it adds to the paper's method, each below with
# its reason (docs/experiments.md has what did not work):
#   1. both pairs train from the first episode (stage1.both_pairs): a load
#      about the base axis spins an idle yaw within a few steps, so the
#      paper's order, the yaw after the pitch pair, cannot start under it;
#   2. every joint acts in torque increments through a cubic map, on top of
#      a fixed low-gain feedback on the measured errors (task.feedback_kp,
#      feedback_kd: PD + gravity's gains, without the gravity);
#   3. the states hold the last period's torque and acceleration, the
#      reference's, the command still pending and how late the last one
#      acted; the yaw's also the pitch links' pose, which sets its inertia;
#   4. both actors are anchored (zero output on the reference) and pay for
#      alternating their output (pairN.smoothness);
#   5. half the episodes on time, the others a quarter to a whole control
#      period late and calm (stageN.command_delays, late_calm_fraction);
#      half the on-time ones also hold a fresh draw from the load envelope;
#   6. the checks run calm, on time, half a period and a period late, and
#      judge the worst; each stage lasts at least 400 episodes, and stage 2
#      until that worst is within 0.5 mm;
#   7. the elbow's increment is scheduled on the measured lateness
#      (task.action_increment_late): an integrator on a delay wants less
#      gain the later it acts.
# Every episode starts with the arm held at rest (the twin's
# twin.start_held): the increments take over from the torque that held it.
# Its seed sweep, in docs/results.md ("The default agent, on every seed"):
#   scripts/seed-sweep.sh configs/default.yaml 1 2 3 4 5 --jobs 2
seed: 1
mode: sequential
checkpoint_every: 50
task:
  # tau bounds per joint, N*m (yaw, shoulder, elbow). The yaw holds what the
  # envelope puts on the base axis (a 0.5 N*m tip torque about z, a 1.5 N
  # sideways push at the tip, 0.4 N*m at the joint) with room to stop it.
  action_scale: [1.0, 1.5, 1.2]
  # Every joint's action is a change, added to the torque it last
  # commanded, through the cubic map (0.4 of the bound's slope at zero):
  # 0.5 N*m a period at most for the yaw, whose inertia is a few 1e-3
  # kg*m^2, 1.2 N*m for joints 2-3.
  action_increment: [0.5, 1.2, 1.2]
  # The elbow's bound a whole period late, linear in the lateness the state
  # measures (observation.command_lateness) from 1.2 on time.
  action_increment_late: [0, 0, 0.4]
  action_linear_fraction: [0.4, 0.4, 0.4]
  # Training episodes end as the owning pair's terminal state once a joint
  # is this far from the reference, rad: the yaw at 0.1, the pitch joints
  # at 0.4, where r1's clip makes every error look alike anyway.
  termination_error: [0.1, 0.4, 0.4]
  # PD + gravity's gains (sim/controllers.h), N*m/rad and N*m*s/rad.
  feedback_kp: [1.0, 2.8, 0.375]
  feedback_kd: [0.06, 0.225, 0.03]
  # symlog(e / 3 mrad): fine resolution at the sub-millimetre errors that
  # matter, bounded inputs after a fall; s1 gets the reference's sin/cos and
  # rates, not in the paper. Pair 2 (the yaw) keeps the paper's s2.
  observation: {error_scale: 0.003, rate_scale: 0.03, integral_scale: 0.003, integral_limit: 0.05,
                desired: true, desired_pair2: true, transform: symlog,
                # The last period's torque and acceleration at joints 2-3
                # (the torque is also what the increment adds to), and the
                # accelerations the reference asks for in the next period:
                # the difference between asked and obtained is what a
                # time-delay controller corrects the torque by. The critic
                # sees the torque, the actor not: time-delay control's law
                # has no torque in it, so a steady load cannot shift where
                # the actor's output crosses zero.
                load: true, torque_scale: 0.1, acceleration_scale: 10, desired_acceleration: true,
                actor_torque: false, load_pair2: true, pending_command: true,
                # How late the last command acted, in periods (0 or 1 here).
                command_lateness: true}
  # Rewards (7) and (8) with two changes. b = 2 s/rad instead of 10: with
  # gamma 0.9, b = 10 made a slow return from a large error worth more than
  # a fast one (the fast return pays its rate term at once, the slow one
  # pays its error term mostly beyond the ten-period horizon), and every
  # policy crept back from a load at a few tenths of a rad/s. f = 0: r2 is
  # the yaw's own error; the tip error it held is mostly the pitch joints',
  # which the yaw cannot act on, and it buried the yaw's share.
  reward: {f: 0, b: 2}
# Both pairs: TD3 (twin critics, delayed actor, target smoothing), 3-step
# returns, 2000 uniformly random steps before the policy acts, a slow actor
# (fast ones saturate their tanh and stay there), gamma 0.9, and rewards
# scaled so that Q stays of order 1-100. smoothness: CAPS's temporal term,
# lambda*|(pi(s) - pi(s'))/scale|^2 in the actor's loss; without it every
# policy's torque alternated from one period to the next, a floor of
# 0.5-1 mm on every path. anchor: each actor's output is pi(s) - pi(s_bar),
# s_bar the state with the pair's tracking errors taken away (errors, rates
# and integrals to zero, measured accelerations to the reference's), zero
# on the reference by construction: without it the incremental policies
# settled at errors of 5-25 mrad where their output happened to cross zero.
pair1: {gamma: 0.9, actor_lr: 3.0e-5, critic_lr: 1.0e-3, rho: 0.005, batch_size: 100, buffer_size: 300000,
        warmup_steps: 500, noise: gaussian, noise_sigma: 0.1, td3: true, policy_delay: 2, n_step: 3,
        random_steps: 2000, reward_scale: 0.1, smoothness: 1.0, anchor: true}
pair2: {gamma: 0.9, actor_lr: 1.0e-5, critic_lr: 1.0e-3, rho: 0.005, batch_size: 100, buffer_size: 300000,
        warmup_steps: 500, noise: gaussian, noise_sigma: 0.1, td3: true, policy_delay: 2, n_step: 3,
        random_steps: 2000, reward_scale: 0.1, smoothness: 1.0, anchor: true}
# Both stages: half the episodes on time, the others late by a quarter to a
# whole period (a draw per episode), the late ones without the scenario's
# loads; half the on-time ones under an envelope draw as well. The checks
# run calm, on time, half a period and a period late, and judge the worst.
# Stage 1 ends on a check within 1.3 mm; stage 2 goes on with the same
# learners, at least 400 episodes, until one is within 0.5 mm (the late
# goal's bound on helix3d).
stage1: {both_pairs: true, trajectory: helix3d, threshold: 0.0013, min_episodes: 400, max_episodes: 2500, evaluate_every: 10,
         command_delays: [0, 0, 0, 0, 0.0025, 0.005, 0.0075, 0.01], late_calm_fraction: 1.0, evaluate_undisturbed: true,
         check_command_delays: [0, 0.005, 0.01], envelope_fraction: 0.5,
         trajectory_mix: [helix3d, 'cycles:1', 'cycles:2', 'cycles:3', 'cycles:4', 'cycles:5', 'cycles:6', 'cycles:7',
                          'cycles:8', 'cycles:9', 'cycles:10', 'cycles:11', 'cycles:12', 'cycles:13', 'cycles:14',
                          'cycles:15', 'cycles:16', 'cycles:17', 'cycles:18', 'cycles:19', 'cycles:20']}
stage2: {trajectory: helix3d, threshold: 0.0005, min_episodes: 400, max_episodes: 2500, evaluate_every: 10,
         command_delays: [0, 0, 0, 0, 0.0025, 0.005, 0.0075, 0.01], late_calm_fraction: 1.0, evaluate_undisturbed: true,
         check_command_delays: [0, 0.005, 0.01], envelope_fraction: 0.5,
         trajectory_mix: [helix3d, 'cycles:1', 'cycles:2', 'cycles:3', 'cycles:4', 'cycles:5', 'cycles:6', 'cycles:7',
                          'cycles:8', 'cycles:9', 'cycles:10', 'cycles:11', 'cycles:12', 'cycles:13', 'cycles:14',
                          'cycles:15', 'cycles:16', 'cycles:17', 'cycles:18', 'cycles:19', 'cycles:20']}
