# configs/default.yaml (anchored actors, b = 2) with twenty random paths
# in stage 2's mix and three other random paths in its check: the stage
# ends only when the policy alone is under the threshold on helix3d and on
# three paths it never trained on, and best.ckpt is the check whose worst
# path was best.
#   scripts/seed-sweep.sh configs/explore/general.yaml 1 2 3 4 5 --jobs 2 --out runs/sweep-general
seed: 1
mode: sequential
checkpoint_every: 50
task:
  # tau bounds per joint, N*m (yaw, shoulder, elbow). The yaw needs only
  # thousandths (its inertia is a few 1e-3 kg*m^2, and a tip torque about a
  # horizontal axis does not load it). Joints 2 and 3 hold gravity (about
  # 0.37 and 0.065 N*m) plus a tip load (the suite's 1 N*m impulse puts
  # about 0.7 N*m on each), with room left to stop the arm.
  action_scale: [0.02, 1.5, 1.2]
  # Joints 2 and 3: the actor's output is a change, added to the torque of
  # the last period. A torque that holds the arm up against gravity and a
  # load then stays where it is at no cost to the network, which learns
  # only how to change it (the structure of time-delay control, with no
  # model in it). The change goes through the cubic map: 0.48 N*m per unit
  # of output at zero (fine steps for tracking), the whole 1.2 N*m at the
  # bound, about what the suite's 1 N*m impulse needs within one period.
  # The yaw's output stays its torque.
  action_increment: [0, 1.2, 1.2]
  action_linear_fraction: [1, 0.4, 0.4]
  # Training episodes end as the owning pair's terminal state once a joint
  # is this far from the reference, rad: the yaw at 0.1, the pitch joints
  # at 0.4, where r1's clip makes every error look alike anyway.
  termination_error: [0.1, 0.4, 0.4]
  # symlog(e / 3 mrad): fine resolution at the sub-millimetre errors that
  # matter, bounded inputs after a fall; s1 gets the reference's sin/cos and
  # rates, not in the paper. Pair 2 (the yaw) keeps the paper's s2.
  observation: {error_scale: 0.003, rate_scale: 0.03, integral_scale: 0.003, integral_limit: 0.05,
                desired: true, desired_pair2: false, transform: symlog,
                # The last period's torque and acceleration at joints 2-3
                # (the torque is also what the increment adds to), and the
                # accelerations the reference asks for in the next period:
                # the difference between asked and obtained is what a
                # time-delay controller corrects the torque by. The critic
                # sees the torque, the actor not: time-delay control's law
                # has no torque in it, so a steady load cannot shift where
                # the actor's output crosses zero.
                load: true, torque_scale: 0.1, acceleration_scale: 10, desired_acceleration: true,
                actor_torque: false}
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
# Stage 1 counts episodes, and during the random steps an episode lasts a
# few steps: 10000 leaves it the env steps it needs.
stage1: {trajectory: circle2d, threshold: 0.01, max_episodes: 10000}
# Stage 2's threshold judges the policy alone (no exploration noise), every
# 10th episode, on the calm arm and on helix3d; its training episodes draw
# their path from helix3d and cycles:1-20 (the Fig. 6 shapes are never
# trained on), under the loads. A policy that reaches the threshold in 50
# episodes has barely felt the loads: it waits 150. At 1 mm the stage ended
# on the first check that happened to pass, and the seeds' policies spread
# from 0.5 to 1 mm; at 0.5 mm a run that never gets there keeps its best
# check (best.ckpt).
stage2: {trajectory: helix3d, threshold: 0.0005, min_episodes: 150, max_episodes: 400, evaluate_every: 10,
         evaluate_undisturbed: true,
         trajectory_mix: [helix3d, 'cycles:1', 'cycles:2', 'cycles:3', 'cycles:4', 'cycles:5', 'cycles:6', 'cycles:7',
                          'cycles:8', 'cycles:9', 'cycles:10', 'cycles:11', 'cycles:12', 'cycles:13', 'cycles:14',
                          'cycles:15', 'cycles:16', 'cycles:17', 'cycles:18', 'cycles:19', 'cycles:20', 'random:1..20'],
         check_trajectories: ['random:1001..1003']}
