"""The cartpole demo graph for a full ROS 2 install: `ros2 launch improper_ros cartpole_demo.launch.py`.

cartpole_sim (pybullet), two unstable LQR gains k1, k2 and the mixer learning to mix them with
SPGE, as `make demo-cartpole` runs them (without the recorder and the final evaluation).
`--show-args` lists the arguments; each applies to every node. The simulator stops after `steps`
steps (0: never) and then the whole launch shuts down.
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
            default_value=PathJoinSubstitution([FindPackageShare("improper_ros"), "config", "cartpole_demo.yaml"]),
            description="Parameter file for every node (node names cartpole_sim, k1, k2, mixer; "
            "use /**/<name> keys with a namespace)",
        ),
        DeclareLaunchArgument("use_sim_time", default_value="false", description="Nodes follow cartpole_sim's /clock"),
        DeclareLaunchArgument("namespace", default_value="", description="Namespace of every node and its topics"),
        DeclareLaunchArgument(
            "log_level", default_value="info", description="Log level of every node: debug, info, warn, error or fatal"
        ),
        DeclareLaunchArgument(
            "steps", default_value="150000",
            description="Simulator steps before the launch ends (make demo-cartpole's default); 0: run until Ctrl-C",
        ),
        DeclareLaunchArgument(
            "episode_steps", default_value="201", description="Steps after which an episode is cut and reset"
        ),
        DeclareLaunchArgument("urdf", default_value="gym", description="gym (l = 0.5 m), paper (l = 1 m) or a URDF"),
        DeclareLaunchArgument("gui", default_value="false", description="Open the pybullet GUI"),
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
        "cartpole_sim",
        "cartpole_sim",
        stop_after=LaunchConfiguration("steps"),
        max_steps=LaunchConfiguration("episode_steps"),
        urdf=LaunchConfiguration("urdf"),
        gui=LaunchConfiguration("gui"),
    )
    return LaunchDescription([
        *_arguments(),
        OpaqueFunction(function=_require_params_file),
        simulator,
        _node("lqr_controller", "k1"),
        _node("lqr_controller", "k2"),
        _node("mixer", "mixer"),
        RegisterEventHandler(OnProcessExit(
            target_action=simulator, on_exit=[EmitEvent(event=Shutdown(reason="cartpole_sim finished"))]
        )),
    ])
