"""Each launch file declares the arguments a ROS user expects (params_file defaulting to the installed
config, use_sim_time, namespace, log_level and the demo's own knobs), each with a description and
applied to every node, and starts the nodes with the right executables, names and parameters.

Everywhere (CI has no `launch`): generate_launch_description() runs against launch_stand_in, which
records what it builds. Where `launch` and `ros2` are installed (the ros2cli build in
shared/tools/ros2cli), the same file is checked against the real classes and really launched;
without them those tests skip and say why.
"""

from __future__ import annotations

import inspect
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml
from launch_stand_in import (
    MODULES,
    DeclareLaunchArgument,
    EmitEvent,
    LaunchConfiguration,
    LaunchContext,
    Node,
    OpaqueFunction,
    PathJoinSubstitution,
    RegisterEventHandler,
    Shutdown,
    load_launch_file,
    stand_in_modules,
)

REPO = Path(__file__).resolve().parents[1]
COMMON = {"params_file", "use_sim_time", "namespace", "log_level"}
EXECUTABLES = {"mixer", "queue_sim", "queue_controller", "cartpole_sim", "lqr_controller", "recorder", "replay",
               "diffdrive_sim", "path_follower"}
DEMOS = {
    "queue_demo.launch.py": {
        "config": "queue_demo.yaml",
        "knobs": {"max_steps": "20000", "rates": "[0.4, 0.4]"},
        "simulator": ("queue_sim", {"max_steps": "max_steps", "rates": "rates"}),
        "nodes": {("queue_sim", "queue_sim"), ("queue_controller", "serve0"), ("queue_controller", "serve1"),
                  ("mixer", "mixer")},
    },
    "cartpole_demo.launch.py": {
        "config": "cartpole_demo.yaml",
        "knobs": {"steps": "150000", "episode_steps": "201", "urdf": "gym", "gui": "false"},
        "simulator": ("cartpole_sim", {"stop_after": "steps", "max_steps": "episode_steps", "urdf": "urdf",
                                       "gui": "gui"}),
        "nodes": {("cartpole_sim", "cartpole_sim"), ("lqr_controller", "k1"), ("lqr_controller", "k2"),
                  ("mixer", "mixer")},
    },
    # a robot on a timer: sim time by default, and a simulator that waits for no listeners
    "robot_demo.launch.py": {
        "config": "robot_demo.yaml",
        "knobs": {"course": "chicane", "real_time_factor": "5.0", "sim_seconds": "300.0", "fast_speed": "1.5",
                  "careful_speed": "0.75"},
        "simulator": ("diffdrive_sim", {"course": "course", "real_time_factor": "real_time_factor",
                                        "stop_after": "sim_seconds"}),
        "nodes": {("diffdrive_sim", "diffdrive_sim"), ("path_follower", "short_lookahead"),
                  ("path_follower", "long_lookahead"), ("path_follower", "careful"), ("mixer", "mixer")},
        "use_sim_time": "true",
        "lock_step": False,
    },
}


def _describe(path: Path):
    with stand_in_modules():
        return load_launch_file(path).generate_launch_description()


def _configurations(value) -> set[str]:
    """Names of every LaunchConfiguration inside a (nested) launch value."""
    if isinstance(value, LaunchConfiguration):
        return {value.variable_name}
    if isinstance(value, dict):
        return set().union(*(_configurations(v) for v in value.values())) if value else set()
    if isinstance(value, list | tuple):
        return set().union(*(_configurations(v) for v in value)) if value else set()
    if isinstance(value, PathJoinSubstitution):
        return _configurations(value.substitutions)
    return set()


@pytest.mark.parametrize("launch_file", sorted(DEMOS))
def test_launch_file_declares_its_arguments_and_nodes(launch_file: str) -> None:
    demo = DEMOS[launch_file]
    description = _describe(REPO / "launch" / launch_file)
    arguments = {e.name: e for e in description.entities if isinstance(e, DeclareLaunchArgument)}
    nodes = [e for e in description.entities if isinstance(e, Node)]

    assert set(arguments) == COMMON | set(demo["knobs"])
    for name, argument in arguments.items():
        assert argument.description and len(argument.description) > 10, f"{name} has no real description"
        assert argument.default_value is not None, f"{name} has no default"
    for name, default in demo["knobs"].items():
        assert arguments[name].default_value == default
    assert arguments["use_sim_time"].default_value == demo.get("use_sim_time", "false")
    assert arguments["namespace"].default_value == ""
    assert arguments["log_level"].default_value == "info"
    # params_file defaults to the installed config: <share of improper_ros>/config/<demo>.yaml
    default = arguments["params_file"].default_value
    assert isinstance(default, PathJoinSubstitution)
    share, *rest = default.substitutions
    assert share.package == "improper_ros" and rest == ["config", demo["config"]]

    assert {(n.executable, n.name) for n in nodes} == demo["nodes"]
    for node in nodes:
        assert node.package == "improper_ros" and node.executable in EXECUTABLES
        assert node.namespace == LaunchConfiguration("namespace")
        assert node.parameters[0] == LaunchConfiguration("params_file"), "the params file comes first"
        assert node.parameters[-1]["use_sim_time"] == LaunchConfiguration("use_sim_time")
        assert node.ros_arguments == ["--log-level", LaunchConfiguration("log_level")]
    simulator_name, knobs = demo["simulator"]
    simulator = next(n for n in nodes if n.name == simulator_name)
    for parameter, argument in knobs.items():
        assert simulator.parameters[-1][parameter] == LaunchConfiguration(argument)
    used = set().union(*(_configurations([n.parameters, n.namespace, n.ros_arguments]) for n in nodes))
    assert used == set(arguments), f"unused: {set(arguments) - used}; undeclared: {used - set(arguments)}"

    handlers = [e.event_handler for e in description.entities if isinstance(e, RegisterEventHandler)]
    assert any(h.target_action is simulator and isinstance(h.on_exit[0], EmitEvent)
               and isinstance(h.on_exit[0].event, Shutdown) for h in handlers), "the launch ends with the simulator"


@pytest.mark.parametrize("launch_file", sorted(DEMOS))
def test_a_missing_params_file_stops_the_launch_before_any_node(launch_file: str, tmp_path: Path) -> None:
    description = _describe(REPO / "launch" / launch_file)
    entities = description.entities
    check = next(e for e in entities if isinstance(e, OpaqueFunction))
    assert entities.index(check) < min(entities.index(e) for e in entities if isinstance(e, Node))
    context = LaunchContext()
    context.launch_configurations["params_file"] = str(tmp_path / "none.yaml")
    with pytest.raises(RuntimeError, match="is not a file"):
        check.function(context)
    context.launch_configurations["params_file"] = str(REPO / "config" / DEMOS[launch_file]["config"])
    assert check.function(context) == []


@pytest.mark.parametrize("launch_file", sorted(DEMOS))
def test_the_config_names_every_launched_node_and_waits_for_exactly_its_listeners(launch_file: str) -> None:
    demo = DEMOS[launch_file]
    description = _describe(REPO / "launch" / launch_file)
    nodes = [e for e in description.entities if isinstance(e, Node)]
    config = yaml.safe_load((REPO / "config" / demo["config"]).read_text())
    for node in nodes:
        # /**/name: the file applies in any namespace the launch is given
        assert f"/**/{node.name}" in config, f"{demo['config']} has no /**/{node.name} entry"
    if not demo.get("lock_step", True):
        return  # a timer-driven simulator steps on its own clock: it waits for nobody
    simulator_name, _ = demo["simulator"]
    wanted = config[f"/**/{simulator_name}"]["ros__parameters"]["min_subscribers"]
    # every node but the simulator subscribes `state`; a larger number makes the launch wait forever
    listeners = len(nodes) - 1
    assert wanted == listeners, f"{simulator_name} waits for {wanted} state subscribers, the launch starts {listeners}"


def _real_launch_available() -> bool:
    try:
        import launch  # noqa: F401
        import launch_ros  # noqa: F401
    except ImportError:
        return False
    return True


REAL_LAUNCH = pytest.mark.skipif(
    not _real_launch_available(),
    reason="launch/launch_ros are not on PyPI: build them with shared/tools/ros2cli to run this test",
)


def _accepted_keywords(cls) -> set[str]:
    names = set()
    for klass in cls.__mro__:
        if "__init__" in vars(klass):
            names |= set(inspect.signature(klass.__init__).parameters) - {"self", "args", "kwargs"}
    return names


@REAL_LAUNCH
def test_stand_in_matches_the_real_signatures() -> None:
    import importlib

    for module_name, members in MODULES.items():
        real_module = importlib.import_module(module_name)
        for name, stand_in in members.items():
            real = getattr(real_module, name)
            extra = _accepted_keywords(stand_in) - _accepted_keywords(real)
            assert not extra, f"{module_name}.{name}: the stand-in accepts {extra}, the real class does not"


@REAL_LAUNCH
@pytest.mark.parametrize("launch_file", sorted(DEMOS))
def test_real_launch_description_declares_the_same_arguments(launch_file: str) -> None:
    module = load_launch_file(REPO / "launch" / launch_file)
    description = module.generate_launch_description()
    arguments = {a.name: a for a in description.get_launch_arguments()}
    assert set(arguments) == COMMON | set(DEMOS[launch_file]["knobs"])
    assert all(a.description for a in arguments.values())


ROS2 = shutil.which("ros2")


@pytest.mark.ros
@REAL_LAUNCH
@pytest.mark.skipif(ROS2 is None, reason="no ros2 command: build ros2cli with shared/tools/ros2cli")
@pytest.mark.parametrize(
    ("launch_file", "arguments", "finished"),
    [
        ("queue_demo.launch.py", ["max_steps:=300"], r"\[t11\.queue_sim\]: finished 300 slots"),
        ("cartpole_demo.launch.py", ["steps:=200"], r"\[t11\.cartpole_sim\]: finished 200 steps"),
    ],
)
def test_ros2_launch_runs_the_graph_to_its_end(ros_domain_id: int, launch_file: str, arguments: list[str],
                                               finished: str) -> None:
    """`ros2 launch improper_ros <file> namespace:=t11 <knob>`: the graph runs, in the namespace, to the
    simulator's last step, and the launch ends there with exit code 0."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(ros_domain_id)}
    result = subprocess.run([ROS2, "launch", "improper_ros", launch_file, "namespace:=t11", *arguments],
                            env=env, capture_output=True, text=True, timeout=180)
    output = result.stdout + result.stderr
    assert result.returncode == 0, output[-3000:]
    assert re.search(finished, output), output[-3000:]
    assert "[t11.mixer]: active: forwarding and learning" in output
    assert "Traceback" not in output
