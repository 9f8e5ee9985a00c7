# The mixer as a production multiplexer in front of robot controllers (twist_mux's place):
# timer ticks with a zero-order hold of the state, Twist commands clamped, per-controller
# timeouts, a dead-man lock, a safe fallback and checkpoints.
# Load with: ros2 run improper_ros mixer --ros-args --params-file config/mixer.yaml
# Every parameter can also be given with -p name:=value; all but the read-only ones
# (tick, rate_hz, seed, variant, robust_addons, features, feature_scale, checkpoint_path, *_type, state_size,
# done_topic) can be changed at run time and are validated (a rejected change keeps the old value).
mixer:
  ros__parameters:
    controllers: [planner, teleop_assist, stop]   # topics: controllers/<name>/command; changeable live
    command_type: geometry_msgs/msg/Twist          # "" = discover from the graph
    state_type: std_msgs/msg/Float64MultiArray     # "" = discover from the graph
    tick: timer                                    # ROS clock: honours use_sim_time
    rate_hz: 20.0
    algorithm: nac                                 # nac, ac, spge, exp3, fixed (with fixed_probabilities)
    variant: robust        # robust | paper (Alg. 2-3 exactly); every learner parameter not set here takes
                           # the variant's value (ros2 param get shows it); setting one overrides just it
    # robust_addons: [nlms, td_standardise, whole_cycle, kesten, trust_region, quadratic]  # the variant's own
    # actor_step_size: 1.0   # e.g. alpha; the mixer logs every field that differs from the paper's ACIL
    learning_enabled: true
    command_timeout: 0.5                           # seconds (ROS time in timer mode)
    controller_timeouts: ["planner:1.0"]           # "name:seconds"; others use command_timeout
    fallback_controller: stop                      # when none is fresh or a lock is engaged; "" = silence
    locks: [deadman]                               # std_msgs/Bool; true = engaged
    lock_timeout: 0.5                              # silent longer (or never heard) = engaged; 0 = never times out
    command_limits: [-1.0, 1.0]                    # clamp of every numeric field
    state_limits: [-1000.0, 1000.0]                # states outside are rejected
    seed: 0
    checkpoint_path: ""                            # e.g. /var/lib/improper_ros/mixer.json; "" = none
    checkpoint_period: 200                         # ticks; also saved on shutdown and by ~/save
