# Robot demo: a two-wheel diff-drive robot (pybullet) on the chicane course, three imperfect
# pure-pursuit followers and the mixer on a 20 Hz sim-time timer learning to mix them (blocks).
# The followers are the picks of the rule in experiments/robot/follower_rule.py for the chicane
# (test_robot_configs_hold_the_rules_followers.py reruns the rule against this file):
# short_lookahead oscillates at speed and leaves the track, long_lookahead cuts the corners,
# careful is long_lookahead at half the speed (test_robot_fixed_mixture_beats_each_follower.py).
# config/robot_rounded_rectangle.yaml is the same graph on the rounded rectangle with that course's picks.
# The keys match these node names in any namespace (/**/name). Start a follower
# with a node-name remap, e.g.
#   ros2 run improper_ros path_follower --ros-args -r __node:=careful --params-file config/robot_demo.yaml
/**/diffdrive_sim:
  ros__parameters:
    course: chicane
    real_time_factor: 5.0
    state_rate_hz: 60.0      # /clock, odom, state, reward and done
    use_stamped: true        # cmd_vel is TwistStamped, as the mixer forwards it
    cmd_vel_timeout: 0.5     # sim seconds; then the robot brakes to rest
    max_speed: 2.0
    max_yaw_rate: 3.0
    max_acceleration: 2.0
    max_yaw_acceleration: 8.0
    departure_distance: 1.0
    departure_penalty: 10.0
    heading_weight: 0.1

/**/short_lookahead:
  ros__parameters:
    controller_name: short_lookahead
    method: pure_pursuit
    speed: 1.5
    lookahead: 0.3
    rate_hz: 30.0

/**/long_lookahead:
  ros__parameters:
    controller_name: long_lookahead
    method: pure_pursuit
    speed: 1.5
    lookahead: 2.1
    rate_hz: 30.0

/**/careful:
  ros__parameters:
    controller_name: careful
    method: pure_pursuit
    speed: 0.75
    lookahead: 2.1
    rate_hz: 30.0

/**/mixer:
  ros__parameters:
    controllers: [short_lookahead, long_lookahead, careful]
    command_type: geometry_msgs/msg/TwistStamped
    state_type: std_msgs/msg/Float64MultiArray
    use_stamped: true
    tick: timer
    rate_hz: 20.0            # on sim time (use_sim_time)
    # blocks (core/blocks.py): each sign of a perturbation of the mixture is held
    # for a 15 s turn, its first 3 s (the last turn's state settling) not scored; two turns make one
    # gradient estimate, a normalised step of 0.3 in theta follows. NAC's one-tick credit cannot see
    # what a follower does over seconds (its update at uniform measured in the gradient check).
    algorithm: blocks
    blocks_unit: ticks       # the robot runs on: a departure is a costly event (its -10), not an episode's end,
                             # so there is no done_topic: the learner sees one continuing run
    blocks_turn: 300         # ticks: 15 s at 20 Hz
    blocks_settle: 60        # ticks: 3 s
    blocks_turns: 2
    blocks_perturbation: 0.5
    blocks_step_size: 0.3
    blocks_context: "4"      # curvature_ahead: where on the course the robot is; its baseline is taken out
    command_timeout: 0.5     # sim seconds: a follower at 30 Hz is fresh well within it
    reward_limits: [-100.0, 0.0]   # -|cte| - 0.1 |heading error| - 10 on a departure (|cte| > 1 m ends it):
                                   # a step never costs 15; an outlier is rejected, not learned
    seed: 0
