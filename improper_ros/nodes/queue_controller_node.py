"""One queue scheduler as a black-box controller node.

Reads `state` (queue lengths) and answers every state with one std_msgs/Int32
on `controllers/<name>/command`: the index of the schedule to serve. A state
re-sent with the same stamp (the simulator heard no command yet) is not
answered twice, so the mixer can number answers by state.
"""

from __future__ import annotations

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Int32

from improper_ros.envs.queues import NETWORKS
from improper_ros.nodes.checked_parameters import CheckedParameters
from improper_ros.nodes.hot_path import enable_hot_path
from improper_ros.nodes.node_main import run_node
from improper_ros.nodes.parameter_declaration import TOPIC_TOKEN, declare, topic_token
from improper_ros.nodes.publication_counts import RECORDED_QOS
from improper_ros.policies.queue_policies import POLICY_KINDS, TIE_BREAKS, make_queue_policy

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class QueueControllerNode(CheckedParameters, Node):
    def __init__(self) -> None:
        super().__init__("queue_controller")
        d = self.declare_parameter
        declare(self, "name", "serve0", "publishes on controllers/<name>/command", read_only=True, check=topic_token,
                constraints=TOPIC_TOKEN)
        d("policy", "serve:0", ParameterDescriptor(description=f"one of {', '.join(POLICY_KINDS)}", read_only=True))
        declare(self, "network", "two_queue", "conflict graph", read_only=True, choices=list(NETWORKS))
        declare(self, "tie_break", "random", "how ties are broken", read_only=True, choices=TIE_BREAKS)
        d("seed", 0, ParameterDescriptor(description="tie-breaking seed", read_only=True))
        p = lambda name: self.get_parameter(name).value  # noqa: E731
        try:
            self.policy = make_queue_policy(p("policy"), NETWORKS[p("network")], p("tie_break"), int(p("seed")))
        except ValueError as error:
            raise self.parameter_error("policy", str(error), f"one of {', '.join(POLICY_KINDS)}") from None
        self.publisher = self.create_publisher(Int32, f"controllers/{p('name')}/command", RECORDED_QOS)
        # answered on node_main's lean loop: the state -> answer path is every tick's critical path
        self.create_subscription(JointState, "state", self._on_state, RELIABLE, callback_group=enable_hot_path(self))
        self.last_stamp: tuple[int, int] | None = None

    def _on_state(self, msg: JointState) -> None:
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if stamp == self.last_stamp and stamp != (0, 0):
            return
        self.last_stamp = stamp
        queues = [int(round(q)) for q in msg.position]
        self.publisher.publish(Int32(data=self.policy(queues)))


def main(args: list[str] | None = None) -> None:
    run_node(QueueControllerNode, args)


if __name__ == "__main__":
    main()
