# The load envelope: the loads armtwin's arm must hold (docs/envelope.md
# says why these bounds). `agent_service evaluate --suite envelope` draws
# its scenarios from it: each one or two loads at once, each of a channel
# and a shape drawn alike, its magnitude uniform in [min_fraction, 1] of
# the channel's bound, its direction uniform (on the sphere for a tip load;
# per joint for joint torques, the largest at the magnitude).
#
# Channels:
#   tip_force     a force at the tip in any direction, up to tip_force N
#   tip_torque    a torque at the tip about any axis, up to tip_torque N*m
#   joint_torque  torques at the joints, each up to joint_torque N*m
# Shapes:
#   constant      from any step of the first half of the episode to its end
#   step          on at any step of the first half, off min_hold s to half
#                 an episode later
#   random_hold   piecewise constant, each component uniform within the
#                 load's, held min_hold to max_hold s
#   impulse       a push (up to impulse_force N) or a knock (up to
#                 impulse_torque N*m) for up to impulse_duration s
#   sine          at min_frequency to max_frequency Hz, any phase
envelope:
  tip_force: 1.5
  tip_torque: 0.5
  joint_torque: 0.4
  impulse_force: 2.0
  impulse_torque: 1.0
  impulse_duration: 0.5
  min_fraction: 0.2
  min_hold: 0.2
  max_hold: 2.0
  min_frequency: 0.1
  max_frequency: 2.0
  pair_fraction: 0.5
  channels: [tip_force, tip_torque, joint_torque]
  shapes: [constant, step, random_hold, impulse, sine]
