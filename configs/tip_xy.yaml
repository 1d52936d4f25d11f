# A policy without load authority about the base axis: trained over DDS
# under the loads of scenarios/training_loads.yaml (random tip torques about
# the world's x and y axes from the first step, which never load the yaw),
# its yaw bounded at 0.02 N*m. It meets the paper's figures, and spins the
# arm under a load about the base axis: the envelope suite's test keeps it
# (models/tip-xy-s5.ckpt) as the policy that must fail the envelope goals.
# It is configs/robust.yaml with these changes, each below with its reason:
#   1. pair 1 acts in torque increments, through a cubic map;
#   2. s1 also gets the reference's accelerations (desired_acceleration),
#      and pair 1's actor does not see the applied torques (its critic does);
#   3. both actors pay for alternating their output (pairN.smoothness);
#   4. stage 2 trains on helix3d and cycles:1-20 drawn per episode, for at
#      least 150 episodes, until its check is under 1.3 mm;
#   5. both actors are anchored: zero output on the reference (pairN.anchor);
#   6. the rate error weighs 2 s/rad, not 10 (reward.b), and the yaw pair's
#      reward is its own joint's (reward.f: 0, scaled like pair 1's).
# Its seed sweep, in docs/results.md ("Tip loads about x and y, on every seed"):
#   scripts/seed-sweep.sh configs/tip_xy.yaml 1 2 3 4 5 --scenario scenarios/training_loads.yaml --jobs 2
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
# 10th episode, on helix3d under the training loads (a fresh draw of them
# each check); its training episodes draw their path from helix3d and
# cycles:1-20 (the Fig. 6 shapes are never trained on), under the loads. A
# policy that reaches the threshold in 50 episodes has barely felt the
# loads: it waits 150. Checked on the calm arm, the check could not tell a
# policy that rides the loads from one that gives way (the constant load was
# missed on two seeds of five); checked under them it can. Under +-0.4 N*m
# the policies' loaded checks fall to 1.0-1.5 mm: at 1.3 mm a stage ends on
# a check that good, and a run that never gets there keeps its best check
# (best.ckpt) after 400 episodes.
stage2: {trajectory: helix3d, threshold: 0.0013, min_episodes: 150, max_episodes: 400, evaluate_every: 10,
         evaluate_undisturbed: false,
         trajectory_mix: [helix3d, 'cycles:1', 'cycles:2', 'cycles:3', 'cycles:4', 'cycles:5', 'cycles:6', 'cycles:7',
                          'cycles:8', 'cycles:9', 'cycles:10', 'cycles:11', 'cycles:12', 'cycles:13', 'cycles:14',
                          'cycles:15', 'cycles:16', 'cycles:17', 'cycles:18', 'cycles:19', 'cycles:20']}
