"""An integer where a double is declared starts the node and sets the double, at start-up (params file)
and live (`ros2 param set /mixer actor_step_size 1` sends an INTEGER), with the usual range check.

The mixer runs as a real process and is asked over DDS; the other nodes read the same params file
through rclpy.init in-process (rcl parses it the same way for both).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from requirements import require

rclpy = require("rclpy")

from mixer_dds_harness import Harness  # noqa: E402
from rcl_interfaces.msg import ParameterType  # noqa: E402
from rcl_interfaces.srv import GetParameters  # noqa: E402

from improper_ros.experiments.demos.ros_processes import NodeProcess  # noqa: E402

pytestmark = pytest.mark.ros


def _parameter_value(harness: Harness, name: str):
    response = harness._call(harness.get_client, GetParameters.Request(names=[name]))
    return response.values[0]


def test_mixer_takes_integers_for_doubles_from_a_params_file_and_live(ros_domain_id: int, tmp_path: Path) -> None:
    params = tmp_path / "mixer.yaml"
    params.write_text("mixer:\n  ros__parameters:\n    actor_step_size: 1\n    state_timeout: 2\n    discount: 0\n")
    mixer = NodeProcess("mixer_node", ["--params-file", str(params)], ros_domain_id, tmp_path / "mixer.log", "mixer")
    harness = Harness(ros_domain_id)
    try:
        value = _parameter_value(harness, "actor_step_size")
        assert (value.type, value.double_value) == (ParameterType.PARAMETER_DOUBLE, 1.0)
        assert _parameter_value(harness, "state_timeout").double_value == 2.0
        assert _parameter_value(harness, "discount").double_value == 0.0

        assert harness.set_parameter("actor_step_size", 2) == (True, "")  # an INTEGER, as ros2 param set sends "2"
        value = _parameter_value(harness, "actor_step_size")
        assert (value.type, value.double_value) == (ParameterType.PARAMETER_DOUBLE, 2.0)

        ok, reason = harness.set_parameter("discount", 1)  # range [0, 0.999] still applies
        assert not ok and "discount" in reason
        assert _parameter_value(harness, "discount").double_value == 0.0
        ok, _ = harness.set_parameter("algorithm", 1)  # integers widen to doubles only
        assert not ok
        assert mixer.alive()
    finally:
        harness.close()
        code = mixer.stop()
    assert code == 0, (tmp_path / "mixer.log").read_text()


def _node_from_params_file(make_node, params_file: Path):
    rclpy.init(args=["--ros-args", "--params-file", str(params_file)])
    try:
        node = make_node()
        values = {name: parameter.value for name, parameter in node.get_parameters_by_prefix("").items()}
        node.destroy_node()
        return values
    finally:
        rclpy.try_shutdown()


def test_every_node_with_doubles_takes_integers_from_a_params_file(ros_domain_id: int, tmp_path: Path) -> None:
    from improper_ros.nodes.cartpole_sim_node import CartpoleSimNode
    from improper_ros.nodes.lqr_controller_node import LqrControllerNode
    from improper_ros.nodes.queue_sim_node import QueueSimNode
    from improper_ros.nodes.recorder_node import RecorderNode
    from improper_ros.nodes.replay_node import ReplayNode

    bag_dir = tmp_path / "some_folder"
    bag_dir.mkdir()
    params = tmp_path / "all.yaml"
    params.write_text(
        "queue_sim:\n  ros__parameters:\n    slot_seconds: 1\n    rates: [0, 1]\n"
        "cartpole_sim:\n  ros__parameters:\n    dt: 1\n    r: 2\n    q_diag: [1, 1, 10, 1]\n"
        "lqr_controller:\n  ros__parameters:\n    r: 1\n    cart_mass: 2\n"
        f"recorder:\n  ros__parameters:\n    flush_period: 2\n    output: {tmp_path / 'bag'}\n"
        f"replay:\n  ros__parameters:\n    rate: 4\n    bag: {bag_dir}\n"
    )
    cases = [
        (QueueSimNode, {"slot_seconds": 1.0, "rates": [0.0, 1.0]}),
        (CartpoleSimNode, {"dt": 1.0, "r": 2.0, "q_diag": [1.0, 1.0, 10.0, 1.0]}),
        (LqrControllerNode, {"r": 1.0, "cart_mass": 2.0}),
        (RecorderNode, {"flush_period": 2.0}),
        (ReplayNode, {"rate": 4.0}),
    ]
    for make_node, expected in cases:
        values = _node_from_params_file(make_node, params)
        for name, value in expected.items():
            got = list(values[name]) if isinstance(value, list) else values[name]
            assert got == value and all(isinstance(v, float) for v in (got if isinstance(got, list) else [got])), (
                f"{make_node.__name__}.{name} = {values[name]!r}"
            )


def test_a_node_written_later_gets_the_same_treatment_for_free(ros_domain_id: int) -> None:
    """Any CheckedParameters node, with a parameter declared the plain rclpy way (as a new node or a
    new mixer parameter would be): an integer is taken for its double, a bad value names it."""
    from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from improper_ros.nodes.checked_parameters import CheckedParameters, StartupParameterError

    class LaterNode(CheckedParameters, Node):
        def __init__(self) -> None:
            super().__init__("later_node")
            self.declare_parameter("later_gain", 0.5, ParameterDescriptor(
                description="a parameter nobody has written yet",
                floating_point_range=[FloatingPointRange(from_value=0.0, to_value=10.0)]))

    rclpy.init(args=["--ros-args", "-p", "later_gain:=2"])
    try:
        node = LaterNode()
        assert node.get_parameter("later_gain").value == 2.0
        result = node.set_parameters([Parameter("later_gain", value=3)])[0]
        assert result.successful and node.get_parameter("later_gain").value == 3.0
        assert not node.set_parameters([Parameter("later_gain", value=11)])[0].successful
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    rclpy.init(args=["--ros-args", "-p", "later_gain:=11"])
    try:
        with pytest.raises(StartupParameterError) as error:
            LaterNode()
    finally:
        rclpy.try_shutdown()
    assert str(error.value) == "later_node: parameter later_gain = 11.0 is not allowed; allowed: a number in [0, 10]"
