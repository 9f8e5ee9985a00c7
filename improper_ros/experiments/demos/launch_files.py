"""What the demo launch files in launch/ share: the arguments every node takes, the params-file check, a node
of this package with them applied, and a launch that ends when its simulator does.

`launch` and `launch_ros` are imported inside the functions, when a launch file calls them: they are not
on PyPI, and test/launch_stand_in.py puts recording stand-ins in their place for the time a launch file
runs (a module-level import would keep whichever came first).
"""

from __future__ import annotations

import os
from typing import Any


def demo_arguments(config: str, node_names: str, clock: str, knobs: dict[str, tuple[str, str]],
                   use_sim_time: str = "false") -> list[Any]:
    """params_file (default: the installed config/<config>), use_sim_time, namespace and log_level, then the
    demo's own knobs ({name: (default, description)}).

    node_names: the nodes the file configures, for the description; clock: what use_sim_time follows.
    """
    from launch.actions import DeclareLaunchArgument
    from launch.substitutions import PathJoinSubstitution
    from launch_ros.substitutions import FindPackageShare

    return [
        DeclareLaunchArgument(
            "params_file",
            default_value=PathJoinSubstitution([FindPackageShare("improper_ros"), "config", config]),
            description=f"Parameter file for every node (node names {node_names}; use /**/<name> keys with a "
                        "namespace)",
        ),
        DeclareLaunchArgument("use_sim_time", default_value=use_sim_time, description=f"Nodes follow {clock}"),
        DeclareLaunchArgument("namespace", default_value="", description="Namespace of every node and its topics"),
        DeclareLaunchArgument(
            "log_level", default_value="info", description="Log level of every node: debug, info, warn, error or fatal"
        ),
        *(DeclareLaunchArgument(name, default_value=default, description=description)
          for name, (default, description) in knobs.items()),
    ]


def require_params_file(context: Any) -> list:
    # launch_ros only warns about a missing parameter file and starts the nodes without it
    path = context.launch_configurations["params_file"]
    if not os.path.isfile(path):
        raise RuntimeError(f"params_file {path!r} is not a file")
    return []


def node(executable: str, name: str, remappings: list | None = None, **parameters: object) -> Any:
    """A node of improper_ros with the params file first, then use_sim_time and `parameters`, in the namespace,
    at the log level."""
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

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


def demo_description(arguments: list[Any], simulator_name: str, simulator_parameters: dict[str, object],
                     nodes: list[Any]) -> Any:
    """The arguments, the params-file check before any node, the simulator (executable and node name
    `simulator_name`) and the nodes; the launch shuts down when the simulator exits."""
    from launch import LaunchDescription
    from launch.actions import EmitEvent, OpaqueFunction, RegisterEventHandler
    from launch.event_handlers import OnProcessExit
    from launch.events import Shutdown

    simulator = node(simulator_name, simulator_name, **simulator_parameters)
    return LaunchDescription([
        *arguments,
        OpaqueFunction(function=require_params_file),
        simulator,
        *nodes,
        RegisterEventHandler(OnProcessExit(
            target_action=simulator, on_exit=[EmitEvent(event=Shutdown(reason=f"{simulator_name} finished"))]
        )),
    ])
