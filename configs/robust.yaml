# The robust agent: configs/tuned.yaml trained under random tip
# loads (scenarios/explore/training_loads_from100.yaml), with the torque to hold them, what
# the last period did in its observation, and stage 2's threshold judged on
# the calm arm. Measured in docs/results.md ("Training under loads"):
#   build/bin/agent_service train --config configs/robust.yaml --scenario scenarios/explore/training_loads_from100.yaml \
#       --in-process --out runs/robust
# scripts/run.sh trains it over DDS, the loads published by disturbance_service.
seed: 1
mode: sequential
checkpoint_every: 50
task:
  # tau bounds per joint, N*m (yaw, shoulder, elbow). Holding the arm up
  # takes about 0.37 and 0.065 N*m at joints 2 and 3; the yaw needs only
  # thousandths (base inertia a few 1e-3 kg*m^2): at the twin's 2 N*m,
  # exploration alone spins the base away.
  # A tip torque loads joints 2 and 3 alike (0.3 N*m in training, 0.5-0.7
  # in the suite's cases): their bounds leave that much over gravity's
  # 0.37 and 0.065 N*m. tuned.yaml's 0.6 and 0.12 cannot hold it.
  action_scale: [0.02, 1.0, 0.8]
  # Training episodes end as the owning pair's terminal state once a joint
  # is this far from the reference, rad: the yaw at 0.1, the pitch joints
  # at 0.4, where r1's clip makes every error look alike anyway.
  termination_error: [0.1, 0.4, 0.4]
  # symlog(e / 3 mrad): fine resolution at the sub-millimetre errors that
  # matter, bounded inputs after a fall; s1 gets the reference's sin/cos and
  # rates (feed-forward: the gravity torque of the pose), not in the paper.
  # Pair 2 (the yaw) keeps the paper's s2: with the pitch joints' features
  # it learned a torque that followed the circle's phase, 2 mm of yaw error.
  observation: {error_scale: 0.003, rate_scale: 0.03, integral_scale: 0.003, integral_limit: 0.05,
                desired: true, desired_pair2: false, transform: symlog,
                # The last period's torque and acceleration at joints 2-3: with
                # the pose, M*qdd + g - tau shows a load within a step, where
                # the integral takes a second.
                load: true, torque_scale: 0.1, acceleration_scale: 10}
# Both pairs: TD3 (twin critics, delayed actor, target smoothing), 3-step
# returns, 2000 uniformly random steps before the policy acts, a slow actor
# (fast ones saturate their tanh and stay there), gamma 0.9 (Table II's 0.6
# sees 2.5 periods ahead; a correction takes ten), and rewards scaled so
# that Q stays of order 1-100 (Adam moves a weight by about its learning
# rate a step).
pair1: {gamma: 0.9, actor_lr: 3.0e-5, critic_lr: 1.0e-3, rho: 0.005, batch_size: 100, buffer_size: 300000,
        warmup_steps: 500, noise: gaussian, noise_sigma: 0.1, td3: true, policy_delay: 2, n_step: 3,
        random_steps: 2000, reward_scale: 0.1}
pair2: {gamma: 0.9, actor_lr: 1.0e-5, critic_lr: 1.0e-3, rho: 0.005, batch_size: 100, buffer_size: 300000,
        warmup_steps: 500, noise: gaussian, noise_sigma: 0.1, td3: true, policy_delay: 2, n_step: 3,
        random_steps: 2000, reward_scale: 0.01}
stage1: {trajectory: circle2d, threshold: 0.01, max_episodes: 2000}
# Stage 2's threshold judges the policy alone (no exploration noise), every
# 10th episode, on the calm arm: the loads are for training, the threshold
# is about tracking (under 0.3 N*m of random load no policy holds 1 mm).
stage2: {trajectory: helix3d, threshold: 0.001, max_episodes: 500, evaluate_every: 10, evaluate_undisturbed: true}
