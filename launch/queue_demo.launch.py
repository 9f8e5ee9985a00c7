"""The queue demo graph for a full ROS 2 install: `ros2 launch improper_ros queue_demo.launch.py`.

queue_sim, two queue_controllers (serve:0, serve:1) and the mixer, as `make demo` runs them (without
the recorder). `--show-args` lists the arguments; each applies to every node. The simulator stops
after `max_steps` slots (0: never) and then the whole launch shuts down, instead of leaving the
rest of the graph idle.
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
            default_value=PathJoinSubstitution([FindPackageShare("improper_ros"), "config", "queue_demo.yaml"]),
            description="Parameter file for every node (node names serve0, serve1, mixer, queue_sim; "
            "use /**/<name> keys with a namespace)",
        ),
        DeclareLaunchArgument("use_sim_time", default_value="false", description="Nodes follow queue_sim's /clock"),
        DeclareLaunchArgument("namespace", default_value="", description="Namespace of every node and its topics"),
        DeclareLaunchArgument(
            "log_level", default_value="info", description="Log level of every node: debug, info, warn, error or fatal"
        ),
        DeclareLaunchArgument(
            "max_steps", default_value="20000",
            description="Slots queue_sim runs before the launch ends (make demo's default); 0: run until Ctrl-C",
        ),
        DeclareLaunchArgument(
            "rates", default_value="[0.4, 0.4]", description="Bernoulli arrival rate of each queue, e.g. [0.4, 0.3]"
        ),
    ]


def _require_params_file(context: LaunchContext) -> list:
    # launch_ros only warns about a missing parameter file and starts the nodes without it
    path = context.launch_configurations["params_file"]
    if not os.path.isfile(path):
        raise RuntimeError(f"params_file {path!r} is not a file")
    return []


def _node(executable: str, name: str, **parameters: object) -> Node:
    return Node(
        package="improper_ros",
        executable=executable,
        name=name,
        namespace=LaunchConfiguration("namespace"),
        parameters=[
            LaunchConfiguration("params_file"),
            {"use_sim_time": LaunchConfiguration("use_sim_time"), **parameters},
        ],
        ros_arguments=["--log-level", LaunchConfiguration("log_level")],
        output="screen",
    )


def generate_launch_description() -> LaunchDescription:
    simulator = _node(
        "queue_sim", "queue_sim", max_steps=LaunchConfiguration("max_steps"), rates=LaunchConfiguration("rates")
    )
    return LaunchDescription([
        *_arguments(),
        OpaqueFunction(function=_require_params_file),
        simulator,
        _node("queue_controller", "serve0"),
        _node("queue_controller", "serve1"),
        _node("mixer", "mixer"),
        RegisterEventHandler(OnProcessExit(
            target_action=simulator, on_exit=[EmitEvent(event=Shutdown(reason="queue_sim finished"))]
        )),
    ])
