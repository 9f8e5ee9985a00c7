"""A stand-in for the few `launch` / `launch_ros` classes our launch files use, for machines without them.

`launch` and `launch_ros` are not on PyPI, so CI cannot import them. To still check what each
launch file's generate_launch_description() builds (its declared arguments, its nodes with their
executables, names, namespaces, parameters and ros_arguments), the launch file is executed against
these classes, which only record what they are given. They accept exactly the keyword arguments the
real Jazzy classes accept (test_stand_in_matches_the_real_signatures compares them where `launch`
is installed), so a misspelt argument fails here as it would under `ros2 launch`. What they cannot
show (that substitutions resolve and the processes start) the test with the real `launch` shows.
"""

from __future__ import annotations

import importlib.util
import sys
import types
from contextlib import contextmanager
from pathlib import Path
from typing import Any


class Recorded:
    """Base: keeps the constructor's arguments; equal when class and arguments are equal."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args, self.kwargs = args, kwargs

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and (other.args, other.kwargs) == (self.args, self.kwargs)

    def __hash__(self) -> int:
        return hash((type(self).__name__, repr(self.args)))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.args!r}, {self.kwargs!r})"


class LaunchDescription(Recorded):
    def __init__(self, initial_entities=None, *, deprecated_reason=None) -> None:
        super().__init__(list(initial_entities or []))
        self.entities = self.args[0]


class DeclareLaunchArgument(Recorded):
    def __init__(self, name, *, default_value=None, description=None, choices=None, condition=None) -> None:
        super().__init__(name, default_value=default_value, description=description, choices=choices)
        self.name, self.default_value, self.description = name, default_value, description


class LaunchConfiguration(Recorded):
    def __init__(self, variable_name, *, default=None) -> None:
        super().__init__(variable_name, default=default)
        self.variable_name = variable_name


class PathJoinSubstitution(Recorded):
    def __init__(self, substitutions) -> None:
        super().__init__(list(substitutions))
        self.substitutions = self.args[0]


class FindPackageShare(Recorded):
    def __init__(self, package) -> None:
        super().__init__(package)
        self.package = package


class Node(Recorded):
    # the keyword arguments of launch_ros.actions.Node and, through **kwargs, of ExecuteProcess
    def __init__(self, *, executable, package=None, name=None, namespace=None, exec_name=None, parameters=None,
                 remappings=None, ros_arguments=None, arguments=None, output="log", emulate_tty=False,
                 respawn=False, respawn_delay=None, additional_env=None, condition=None) -> None:
        super().__init__(executable=executable, package=package, name=name, namespace=namespace,
                         parameters=parameters, remappings=remappings, ros_arguments=ros_arguments,
                         arguments=arguments, output=output)
        self.executable, self.package, self.name, self.namespace = executable, package, name, namespace
        self.parameters, self.ros_arguments = list(parameters or []), list(ros_arguments or [])


class OpaqueFunction(Recorded):
    def __init__(self, *, function, args=None, kwargs=None, condition=None) -> None:
        super().__init__(function=function, args=args, kwargs=kwargs)
        self.function = function


class LaunchContext:
    """Only what an OpaqueFunction of ours reads: the launch configurations (argument values)."""

    def __init__(self, *, argv=None, noninteractive=False) -> None:
        self.launch_configurations: dict[str, str] = {}


class RegisterEventHandler(Recorded):
    def __init__(self, event_handler, *, condition=None) -> None:
        super().__init__(event_handler)
        self.event_handler = event_handler


class OnProcessExit(Recorded):
    def __init__(self, *, target_action=None, on_exit, handle_once=False) -> None:
        super().__init__(target_action=target_action, on_exit=on_exit)
        self.target_action, self.on_exit = target_action, on_exit


class EmitEvent(Recorded):
    def __init__(self, *, event, condition=None) -> None:
        super().__init__(event=event)
        self.event = event


class Shutdown(Recorded):
    def __init__(self, *, reason="reason not given", due_to_sigint=False) -> None:
        super().__init__(reason=reason)
        self.reason = reason


# module -> names, as the launch files import them (`from launch.actions import ...`)
MODULES = {
    "launch": {"LaunchContext": LaunchContext, "LaunchDescription": LaunchDescription},
    "launch.actions": {"DeclareLaunchArgument": DeclareLaunchArgument, "EmitEvent": EmitEvent,
                       "OpaqueFunction": OpaqueFunction, "RegisterEventHandler": RegisterEventHandler},
    "launch.event_handlers": {"OnProcessExit": OnProcessExit},
    "launch.events": {"Shutdown": Shutdown},
    "launch.substitutions": {"LaunchConfiguration": LaunchConfiguration,
                             "PathJoinSubstitution": PathJoinSubstitution},
    "launch_ros": {},
    "launch_ros.actions": {"Node": Node},
    "launch_ros.substitutions": {"FindPackageShare": FindPackageShare},
}


@contextmanager
def stand_in_modules():
    """sys.modules holds the stand-ins (and no real launch module) meanwhile."""
    saved = {name: sys.modules.get(name) for name in MODULES}
    try:
        for name, members in MODULES.items():
            module = types.ModuleType(name)
            module.__dict__.update(members)
            sys.modules[name] = module
        yield
    finally:
        for name, module in saved.items():
            if module is None:
                sys.modules.pop(name, None)
            else:
                sys.modules[name] = module


def load_launch_file(path: Path) -> types.ModuleType:
    """Import a launch file as a module (whatever `launch` sys.modules holds now)."""
    spec = importlib.util.spec_from_file_location(f"launch_file_{path.stem.replace('.', '_')}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
