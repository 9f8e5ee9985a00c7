# An existing twist_mux configuration, kept as it is, with learned controllers added.
# The twist_mux part below (node name, topics, locks, use_stamped) is what a robot already has;
# the mixer reads it unchanged. Run the mixer in twist_mux's place:
#   ros2 run improper_ros mixer --ros-args -r __node:=twist_mux \
#     --params-file twist_mux_example.yaml -r command:=cmd_vel_out
# Without the "learned controllers" block the mixer is a twist_mux; with it, the learned mixture
# of the controllers is one more input, at mixture_priority.
twist_mux:
  ros__parameters:
    use_stamped: true
    topics:
      navigation:
        topic   : nav_vel
        timeout : 0.5
        priority: 10
      keyboard:
        topic   : key_vel
        timeout : 0.5
        priority: 90
      joystick:
        topic   : joy_vel
        timeout : 0.5
        priority: 100
    locks:
      pause:
        topic   : pause_navigation
        timeout : 0.0
        priority: 100
      e_stop:
        topic   : e_stop
        timeout : 0.5
        priority: 255

    # --- learned controllers: added; nothing above changes ---
    controllers: [dwb, regulated_pure_pursuit]     # each publishes on controllers/<name>/command
    command_type: geometry_msgs/msg/TwistStamped
    mixture_priority: 50                           # over navigation (10), under keyboard (90) and joystick
    state_type: std_msgs/msg/Float64MultiArray     # e.g. [tracking error, speed] from a small node
    tick: timer
    rate_hz: 20.0
    hold_ticks: 10                                 # keep a sampled controller 0.5 s: no chattering drive train
    algorithm: nac
    command_timeout: 0.5
    reward_limits: [-1000.0, 1000.0]               # your reward's range: an outlier is rejected, not learned
    checkpoint_path: ""                            # set it on the robot: learning survives restarts
