# The robot graph of config/robot_demo.yaml on the rounded_rectangle course, with the followers the rule
# of experiments/robot/follower_rule.py picks for it (test_robot_configs_hold_the_rules_followers.py):
# with each follower's commands forwarded as they arrive, every pure pursuit from 0.2 m lookahead follows
# this course within a millimetre, so the rule's short lookahead is 0.1 m at 2.0 m/s (it oscillates), the
# long one 1.9 m (it cuts the corners) and careful is the long one at half the speed. Learner as there.
#   improper-ros demo robot --course rounded_rectangle  (or ros2 launch ... with this file)
/**/diffdrive_sim:
  ros__parameters:
    course: rounded_rectangle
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
    speed: 2.0
    lookahead: 0.1
    rate_hz: 30.0

/**/long_lookahead:
  ros__parameters:
    controller_name: long_lookahead
    method: pure_pursuit
    speed: 2.0
    lookahead: 1.9
    rate_hz: 30.0

/**/careful:
  ros__parameters:
    controller_name: careful
    method: pure_pursuit
    speed: 1.0
    lookahead: 1.9
    rate_hz: 30.0

/**/mixer:
  ros__parameters:
    controllers: [short_lookahead, long_lookahead, careful]
    command_type: geometry_msgs/msg/TwistStamped
    state_type: std_msgs/msg/Float64MultiArray
    use_stamped: true
    tick: timer
    rate_hz: 20.0            # on sim time (use_sim_time)
    # halving (core/halving.py): successive halving over the 15 mixtures of the 0.25 simplex grid on the
    # one continuing run. Each mixture is held for a 25 s block, its first 5 s (the last block's state
    # settling) not scored; the best third goes on, playing twice as many blocks each round (15 x 1,
    # 5 x 2, 2 x 4 blocks: 16,500 ticks, 825 sim s), and the winner is then held. A tick's credit (NAC)
    # cannot see what a follower does over seconds, and the blocks gradient (algorithm: blocks, the
    # gradient check's learner) moves too little in 1,000 sim s: bench/robot_learner.py measures them.
    algorithm: halving       # the robot runs on: a departure is a costly event (its -10), not an episode's end,
                             # so there is no done_topic: the learner sees one continuing run
    halving_grid_step: 0.25
    halving_block: 500       # ticks: 25 s at 20 Hz
    halving_settle: 100      # ticks: 5 s
    halving_blocks: 1
    halving_keep: 0.3333333333333333
    command_timeout: 0.5     # sim seconds: a follower at 30 Hz is fresh well within it
    reward_limits: [-100.0, 0.0]   # -|cte| - 0.1 |heading error| - 10 on a departure (|cte| > 1 m ends it):
                                   # a step never costs 15; an outlier is rejected, not learned
    seed: 0
