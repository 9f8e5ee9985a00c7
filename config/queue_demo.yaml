# The queue demo: two "always serve queue i" schedulers, neither of which can
# stabilise lambda = (0.4, 0.4) alone, and a mixer that learns to mix them.
# Load with: ros2 run improper_ros <exe> --ros-args --params-file queue_demo.yaml
# (keys match these node names in any namespace: /**/name). queue_sim stops after max_steps
# slots, the length of `make demo`; -p max_steps:=0 (or the launch's max_steps:=0) runs forever.
/**/queue_sim:
  ros__parameters:
    network: two_queue
    rates: [0.4, 0.4]
    buffer: 1000
    seed: 0
    max_steps: 20000
    min_subscribers: 3        # mixer + two controllers, so no state is lost at start-up
/**/serve0:
  ros__parameters:
    name: serve0
    policy: "serve:0"
/**/serve1:
  ros__parameters:
    name: serve1
    policy: "serve:1"
/**/mixer:
  ros__parameters:
    controllers: [serve0, serve1]
    command_type: std_msgs/msg/Int32
    state_type: sensor_msgs/msg/JointState
    tick: state
    algorithm: nac
    variant: robust
    theta_init: [1.3862944, 0.0]   # pi(serve0) = 0.8: queue 2 grows first, then the mixture drains it
    discount: 0.9
    reward_limits: [-2000.0, 0.0]   # -sum Q with 2 queues of buffer 1000: a reward outside is no queue's
    command_timeout: 0.5      # below queue_sim.resend_period (2 s)
    seed: 0
    checkpoint_period: 1000
