"""A bare relay: forwards one controller's command to `command`, nothing else.

The latency benchmark's baseline: the least a multiplexer in rclpy can do
(one subscription, one publish per message), so the mixer's overhead is
measured against it rather than against an absolute number.
"""

from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from improper_ros.nodes.checked_parameters import CheckedParameters
from improper_ros.nodes.message_adapters import import_message_type
from improper_ros.nodes.node_main import run_node

# the mixer's command QoS, so both sides of the comparison pay the same DDS costs
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class RelayNode(CheckedParameters, Node):
    def __init__(self) -> None:
        super().__init__("relay")
        self.declare_parameter(
            "controller", "serve0", ParameterDescriptor(description="relays controllers/<name>/command", read_only=True)
        )
        self.declare_parameter(
            "command_type", "std_msgs/msg/Int32", ParameterDescriptor(description="message type", read_only=True)
        )
        message_type = import_message_type(self.get_parameter("command_type").value)
        name = self.get_parameter("controller").value
        self.publisher = self.create_publisher(message_type, "command", COMMAND_QOS)
        self.create_subscription(message_type, f"controllers/{name}/command", self._forward, COMMAND_QOS)

    def _forward(self, msg: Any) -> None:
        self.publisher.publish(msg)


def main(args: list[str] | None = None) -> None:
    run_node(RelayNode, args)


if __name__ == "__main__":
    main()
