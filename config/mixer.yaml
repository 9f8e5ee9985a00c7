# The mixer as a production multiplexer in front of robot controllers (twist_mux's place):
# twist_mux's inputs and locks (topics.*, locks.*) above the learned mixture of the controllers,
# timer ticks with a zero-order hold of the state, a dwell time, Twist commands clamped,
# per-controller timeouts and checkpoints.
# Load with: ros2 run improper_ros mixer --ros-args --params-file config/mixer.yaml
# Every parameter can also be given with -p name:=value; all but the read-only ones
# (tick, rate_hz, seed, variant, robust_addons, features, feature_scale, policy_features, policy_feature_scale,
# checkpoint_path, *_type, state_size,
# done_topic, truncated_topic, hold_ticks, use_stamped, topics.*, locks.*) can be changed at run time and are
# validated (a rejected change keeps the old value).
mixer:
  ros__parameters:
    controllers: [planner, teleop_assist]          # learned; topics: controllers/<name>/command; changeable live
    command_type: geometry_msgs/msg/TwistStamped   # what the controllers publish; "" = discover from the graph
    use_stamped: true                              # twist_mux's: output and override inputs TwistStamped
    state_type: std_msgs/msg/Float64MultiArray     # "" = discover from the graph
    tick: timer                                    # ROS clock: honours use_sim_time
    rate_hz: 20.0
    hold_ticks: 10                                 # dwell: a sampled controller drives for 0.5 s
    reward_aggregation: mean                       # mean | sum | latest of the rewards received during a tick;
                                                   # a tick with none takes the latest (ticks_without_reward)
    mixture_priority: 10                           # the learned mixture among the inputs below
    zero_on_lock: true                             # one zero command when a lock masks what was driving
    topics:                                        # twist_mux's layout, unchanged
      joystick:
        topic: joy_vel
        timeout: 0.5
        priority: 100
      stop:                                        # below the mixture: drives while no learned one is fresh
        topic: controllers/stop/command
        timeout: 0.5
        priority: 5
    locks:
      deadman:                                     # Bool true, or silent for 0.5 s (never heard counts) = locked
        topic: deadman
        timeout: 0.5
        priority: 255
    algorithm: nac                                 # nac, ac, spge, exp3, fixed (with fixed_probabilities)
    variant: robust        # robust | paper (Alg. 2-3 exactly); every learner parameter not set here takes
                           # the variant's value (ros2 param get shows it); setting one overrides just it
    # robust_addons: [nlms, td_standardise, whole_cycle, kesten, trust_region, quadratic]  # the variant's own
    # actor_step_size: 1.0   # e.g. alpha; the mixer logs every field that differs from the paper's ACIL
    discount: 0.9          # per tick; the learner gets discount^hold_ticks per decision
    learning_enabled: true
    command_timeout: 0.5                           # seconds (ROS time in timer mode)
    controller_timeouts: ["planner:1.0"]           # "name:seconds"; others use command_timeout
    command_limits: [-1.0, 1.0]                    # clamp of every numeric field of the controllers' commands
    state_limits: [-1000.0, 1000.0]                # states outside are rejected
    reward_limits: [-1000.0, 1000.0]               # set to your reward's range: one outlier outside is
                                                   # rejected instead of fixing the mixture for good
    seed: 0
    checkpoint_path: ""                            # e.g. /var/lib/improper_ros/mixer.json; "" = none
    checkpoint_period: 200                         # ticks; also saved on shutdown and by ~/save
