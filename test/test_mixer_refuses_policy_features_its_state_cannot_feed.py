"""policy_features naming a state field the state does not have: with state_size given the mixer exits at
start-up (test_bad_startup_values_exit_2_with_one_fatal_line); without it the first state shows the
problem, and the mixer rejects every such state with the reason instead of dying in its callback. A state
of the right size is taken by a mixer with the same field in range, so the rejection is the field's."""

from __future__ import annotations

import rclpy
from sensor_msgs.msg import JointState

from improper_ros.nodes.mixer_node import MixerNode

DOMAIN_ID = 153  # nothing is spun, but the node still joins a domain: keep off the shared ones


def _state_callback(policy_features: str):
    rclpy.init(args=["--ros-args", "-p", "controllers:=[a, b]", "-p", "command_type:=std_msgs/msg/Float64",
                     "-p", f"policy_features:={policy_features}"], domain_id=DOMAIN_ID)
    node = MixerNode()
    callback = next(s.callback for s in node.subscriptions if s.topic_name.lstrip("/") == "state")
    return node, callback


def test_a_field_beyond_the_state_is_rejected_with_the_reason() -> None:
    for fields, rejected in (("fields:1", False), ("fields:5", True)):
        node, on_state = _state_callback(fields)
        try:
            for _ in range(3):
                on_state(JointState(position=[1.0, 2.0]))
            if rejected:
                assert node.rejected["state"] == 3 and node.core.learner is None
                assert "names field 5, but the state has 2" in node.last_rejection
            else:
                assert node.rejected["state"] == 0 and node.core.learner.policy_dim == 2
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
