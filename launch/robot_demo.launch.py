"""The robot demo graph for a full ROS 2 install: `ros2 launch improper_ros robot_demo.launch.py`.

diffdrive_sim (pybullet, paced at `real_time_factor`, sim time on /clock), the three path followers
the rule of experiments/robot/follower_rule.py picks (short_lookahead, long_lookahead, careful; each
on its own 30 Hz sim-time timer) and the mixer on a 20 Hz sim-time timer forwarding the chosen
follower's TwistStamped onto cmd_vel. `--show-args` lists the arguments; each common one applies to
every node. The simulator stops after `sim_seconds` (0: never) and then the whole launch shuts down.
"""

from launch import LaunchDescription
from launch.substitutions import LaunchConfiguration

from improper_ros.experiments.demos.launch_files import demo_arguments, demo_description, node

KNOBS = {
    "course": ("chicane", "rounded_rectangle or chicane"),
    "real_time_factor": ("5.0", "Sim seconds per wall second; 0: as fast as the simulator can"),
    "sim_seconds": ("300.0", "Sim seconds before the launch ends; 0: run until Ctrl-C"),
    "fast_speed": ("1.5", "Speed (m/s) of short_lookahead and long_lookahead"),
    "careful_speed": ("0.75", "Speed (m/s) of careful"),
}
# diffdrive_sim's parameter for each of its knobs (the speeds are the followers')
SIMULATOR = {"course": "course", "real_time_factor": "real_time_factor", "stop_after": "sim_seconds"}


def generate_launch_description() -> LaunchDescription:
    arguments = demo_arguments("robot_demo.yaml", "diffdrive_sim, short_lookahead, long_lookahead, careful, mixer",
                               "diffdrive_sim's /clock (the followers' and mixer's timers)", KNOBS, use_sim_time="true")
    fast, careful = LaunchConfiguration("fast_speed"), LaunchConfiguration("careful_speed")
    nodes = [
        node("path_follower", "short_lookahead", speed=fast),
        node("path_follower", "long_lookahead", speed=fast),
        node("path_follower", "careful", speed=careful),
        node("mixer", "mixer", remappings=[("command", "cmd_vel")]),
    ]
    simulator = {parameter: LaunchConfiguration(knob) for parameter, knob in SIMULATOR.items()}
    return demo_description(arguments, "diffdrive_sim", simulator, nodes)
