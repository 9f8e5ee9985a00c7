"""The robot demo graph for a full ROS 2 install: `ros2 launch improper_ros robot_demo.launch.py`.

diffdrive_sim (pybullet, paced at `real_time_factor`, sim time on /clock), the three path followers
the rule of experiments/paper/follower_rule.py picks (short_lookahead, long_lookahead, careful; each
on its own 30 Hz sim-time timer) and the mixer on a 20 Hz sim-time timer forwarding the chosen
follower's TwistStamped onto cmd_vel. `--show-args` lists the arguments; each common one applies to
every node. The simulator stops after `sim_seconds` (0: never) and then the whole launch shuts down.
"""

import os

from launch import LaunchContext, LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def _arguments() -> list[DeclareLaunchArgument]:
    return [
        DeclareLaunchArgument(
            "params_file",
            default_value=PathJoinSubstitution([FindPackageShare("improper_ros"), "config", "robot_demo.yaml"]),
            description="Parameter file for every node (node names diffdrive_sim, short_lookahead, long_lookahead, "
            "careful, mixer; use /**/<name> keys with a namespace)",
        ),
        DeclareLaunchArgument("use_sim_time", default_value="true",
                              description="Nodes follow diffdrive_sim's /clock (the followers' and mixer's timers)"),
        DeclareLaunchArgument("namespace", default_value="", description="Namespace of every node and its topics"),
        DeclareLaunchArgument(
            "log_level", default_value="info", description="Log level of every node: debug, info, warn, error or fatal"
        ),
        DeclareLaunchArgument("course", default_value="chicane", description="rounded_rectangle or chicane"),
        DeclareLaunchArgument("real_time_factor", default_value="5.0",
                              description="Sim seconds per wall second; 0: as fast as the simulator can"),
        DeclareLaunchArgument("sim_seconds", default_value="300.0",
                              description="Sim seconds before the launch ends; 0: run until Ctrl-C"),
        DeclareLaunchArgument("fast_speed", default_value="1.5",
                              description="Speed (m/s) of short_lookahead and long_lookahead"),
        DeclareLaunchArgument("careful_speed", default_value="0.75", description="Speed (m/s) of careful"),
    ]


def _require_params_file(context: LaunchContext) -> list:
    # launch_ros only warns about a missing parameter file and starts the nodes without it
    path = context.launch_configurations["params_file"]
    if not os.path.isfile(path):
        raise RuntimeError(f"params_file {path!r} is not a file")
    return []


def _node(executable: str, name: str, remappings: list | None = None, **parameters: object) -> Node:
    return Node(
        package="improper_ros",
        executable=executable,
        name=name,
        namespace=LaunchConfiguration("namespace"),
        parameters=[
            LaunchConfiguration("params_file"),
            {"use_sim_time": LaunchConfiguration("use_sim_time"), **parameters},
        ],
        remappings=remappings,
        ros_arguments=["--log-level", LaunchConfiguration("log_level")],
        output="screen",
    )


def generate_launch_description() -> LaunchDescription:
    simulator = _node(
        "diffdrive_sim",
        "diffdrive_sim",
        course=LaunchConfiguration("course"),
        real_time_factor=LaunchConfiguration("real_time_factor"),
        stop_after=LaunchConfiguration("sim_seconds"),
    )
    return LaunchDescription([
        *_arguments(),
        OpaqueFunction(function=_require_params_file),
        simulator,
        _node("path_follower", "short_lookahead", speed=LaunchConfiguration("fast_speed")),
        _node("path_follower", "long_lookahead", speed=LaunchConfiguration("fast_speed")),
        _node("path_follower", "careful", speed=LaunchConfiguration("careful_speed")),
        _node("mixer", "mixer", remappings=[("command", "cmd_vel")]),
        RegisterEventHandler(OnProcessExit(
            target_action=simulator, on_exit=[EmitEvent(event=Shutdown(reason="diffdrive_sim finished"))]
        )),
    ])
