"""Start-up values that are no error start the mixer, and what they decide is said and followed.

Real mixer processes, read over DDS (the graph's advertised types):
- `controllers:=[]` (an empty list, which rcl hands over untyped) is "no controllers": a twist_mux,
  not the ParameterUninitializedException traceback it was.
- An explicit `command_type: geometry_msgs/msg/Twist` wins over use_stamped's default (true): the
  mixer publishes Twist on `command` and subscribes Twist on its topics.* inputs, and one INFO line
  says so (a twist_mux user's Twist publishers would otherwise never match, silently). Set both,
  with controllers, and the controllers' Twist is converted to TwistStamped, as the README says.
- `state_type: ''` (discover it): a discovered type the mixer cannot read is said and not subscribed.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import rclpy
from waiting import wait_for

from improper_ros.experiments.demos.ros_processes import NodeProcess, parameter_args

pytestmark = pytest.mark.ros

TWIST, STAMPED = "geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped"
JOY = {"topics.joy.topic": "joy", "topics.joy.timeout": "0.5", "topics.joy.priority": "100"}


def _types(node: rclpy.node.Node, topic: str, publishers: bool) -> set[str]:
    infos = node.get_publishers_info_by_topic(topic) if publishers else node.get_subscriptions_info_by_topic(topic)
    return {info.topic_type for info in infos}


@pytest.mark.parametrize(("parameters", "command", "inputs", "said"), [
    ({"controllers": "[]", **JOY}, STAMPED, STAMPED, "no learned controllers: 1 inputs muxed as twist_mux"),
    ({"command_type": TWIST, **JOY}, TWIST, TWIST, f"carry {TWIST}, as command_type says"),
    ({"controllers": "[a,b]", "command_type": TWIST, "use_stamped": "true", "tick": "timer", **JOY},
     STAMPED, STAMPED, f"controllers' {TWIST} commands go out as {STAMPED}"),
])
def test_the_mixer_starts_says_and_follows(
    parameters: dict[str, str], command: str, inputs: str, said: str, ros_domain_id: int, tmp_path: Path
) -> None:
    log = tmp_path / "mixer.log"
    mixer = NodeProcess("mixer_node", parameter_args(parameters), ros_domain_id, log, "mixer")
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain_id)
    node = rclpy.create_node("startup_choices_probe", context=context)
    try:
        wait_for(lambda: _types(node, "/command", publishers=True), 20.0, "the mixer's command publisher")
        wait_for(lambda: _types(node, "/joy", publishers=False), 10.0, "the mixer's joy subscription")
        assert _types(node, "/command", publishers=True) == {command}
        assert _types(node, "/joy", publishers=False) == {inputs}
        if "controllers" in parameters and parameters["controllers"] != "[]":
            wait_for(lambda: _types(node, "/controllers/a/command", publishers=False), 10.0, "a's subscription")
            assert _types(node, "/controllers/a/command", publishers=False) == {TWIST}
        assert mixer.alive()
        wait_for(lambda: said in log.read_text(), 5.0, f"the line {said!r}")
        assert "Traceback" not in log.read_text()
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        mixer.stop()


def test_a_discovered_state_type_it_cannot_read_is_refused_not_subscribed(ros_domain_id: int, tmp_path: Path) -> None:
    """state_type '' (discover): a graph that carries std_msgs/String on `state` gets an ERROR line
    and no subscription (once the mixer subscribed, then crashed on the first message)."""
    from std_msgs.msg import String

    log = tmp_path / "mixer.log"
    parameters = {"controllers": "[a,b]", "state_type": "''", "command_type": "std_msgs/msg/Float64"}
    mixer = NodeProcess("mixer_node", parameter_args(parameters), ros_domain_id, log, "mixer")
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain_id)
    node = rclpy.create_node("state_type_probe", context=context)
    publisher = node.create_publisher(String, "state", 10)
    try:
        wait_for(lambda: _types(node, "/command", publishers=True), 20.0, "the mixer's command publisher")
        said = "state_type discovered from the graph: the mixer cannot read std_msgs/msg/String states"
        wait_for(lambda: said in log.read_text(), 10.0, f"the line {said!r}")
        for _ in range(5):
            publisher.publish(String(data="not a number"))
        assert _types(node, "/state", publishers=False) == set(), "the mixer subscribed a type it cannot read"
        assert mixer.alive() and "Traceback" not in log.read_text()
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        mixer.stop()
