"""Queue network simulator bridge, lock-step with its command.

Publishes the state (sensor_msgs/JointState: names q0..q{N-1}, position =
queue lengths, stamped with sim time) and waits for one std_msgs/Int32
command (index of the schedule to serve); then steps once, publishes the
reward (std_msgs/Float64, -sum Q) *before* the next state, and /clock.

The first state waits for `min_subscribers` state subscribers, a command
publisher, `paused` false and every subscription the graph shows matched
(nodes/start_gate.py); while `paused` no new state goes out. Every second, and
once more when `max_steps` slots are done, /diagnostics carries the messages
published per topic (nodes/publication_counts.py).
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.clock import Clock as SteadyClock
from rclpy.clock import ClockType
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Int32

from improper_ros.envs.queues import NETWORKS, QueueNetwork, QueueNetworkConfig, RatePhase
from improper_ros.nodes.checked_parameters import CheckedParameters
from improper_ros.nodes.hot_path import enable_hot_path
from improper_ros.nodes.lock_step import LockStepSimulator
from improper_ros.nodes.node_main import run_node
from improper_ros.nodes.parameter_declaration import declare
from improper_ros.nodes.publication_counts import CountedPublisher, simulator_status
from improper_ros.nodes.queue_sim_parameters import check_queue_sim_parameters, network_queues
from improper_ros.nodes.start_gate import StartGate

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
MAX_SLOTS = 10**15  # slot counts (max_steps, switch_at): far beyond any run, inside int64


class QueueSimNode(CheckedParameters, LockStepSimulator):
    def __init__(self) -> None:
        super().__init__("queue_sim")
        d = self.declare_parameter
        declare(self, "network", "two_queue", "conflict graph", read_only=True, choices=list(NETWORKS))
        per_queue = ", ".join(f"{name}: {network_queues(name)}" for name in NETWORKS)
        d("rates", [0.4, 0.4], ParameterDescriptor(
            description="Bernoulli arrival rate per queue", read_only=True,
            additional_constraints=f"one rate in [0, 1] per queue of the network ({per_queue})"))
        d(
            "switch_at",
            -1,
            ParameterDescriptor(description="slot at which rates_after start; -1 = never", read_only=True,
                                integer_range=[IntegerRange(from_value=-1, to_value=MAX_SLOTS)]),
        )
        d("rates_after", [0.0], ParameterDescriptor(description="arrival rates from switch_at on", read_only=True))
        d(
            "buffer",
            1000,
            ParameterDescriptor(
                description="queue capacity; arrivals beyond are dropped",
                read_only=True,
                integer_range=[IntegerRange(from_value=1, to_value=10**9)],
            ),
        )
        d("seed", 0, ParameterDescriptor(description="arrival seed", read_only=True,
                                         integer_range=[IntegerRange(from_value=0, to_value=2**63 - 1)]))
        d("max_steps", 0, ParameterDescriptor(description="stop after this many slots; 0 = run forever",
                                              integer_range=[IntegerRange(from_value=0, to_value=MAX_SLOTS)]))
        d("exit_when_done", True, ParameterDescriptor(description="exit the process after max_steps slots"))
        d(
            "slot_seconds",
            0.01,
            ParameterDescriptor(
                description="sim time per slot, published on /clock",
                read_only=True,
                floating_point_range=[FloatingPointRange(from_value=1e-6, to_value=3600.0)],
            ),
        )
        d(
            "min_subscribers",
            1,
            ParameterDescriptor(
                description="wait for this many state subscribers before the first state", read_only=True,
                integer_range=[IntegerRange(from_value=0, to_value=1000)],
            ),
        )
        d(
            "resend_period",
            2.0,
            ParameterDescriptor(
                description="re-publish the current state, with a new stamp, if no command came for this long; "
                "keep it above the mixer's command_timeout",
                floating_point_range=[FloatingPointRange(from_value=0.001, to_value=3600.0)],
            ),
        )
        check_queue_sim_parameters(self)
        p = lambda name: self.get_parameter(name).value  # noqa: E731
        changes = ()
        if p("switch_at") >= 0:
            changes = (RatePhase(int(p("switch_at")), tuple(p("rates_after"))),)
        self.env = QueueNetwork(
            QueueNetworkConfig(
                rates=tuple(p("rates")), schedules=NETWORKS[p("network")], buffer=int(p("buffer")), rate_changes=changes
            ),
            seed=int(p("seed")),
        )
        self.queues = self.env.reset()
        self.slot_ns = int(p("slot_seconds") * 1e9)
        self.state_pub = CountedPublisher.create(self, JointState, "state", RELIABLE)
        self.reward_pub = CountedPublisher.create(self, Float64, "reward", RELIABLE)
        self.clock_pub = CountedPublisher.create(self, Clock, "/clock", 10)
        self.published = [self.clock_pub, self.state_pub, self.reward_pub]
        self.status_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.gate = StartGate(self, self.published, self._start)
        # re-filled every slot instead of rebuilt (building one validates the list of names each time)
        self.state_msg = JointState(name=[f"q{i}" for i in range(self.env.num_queues)])
        self.clock_msg, self.reward_msg = Clock(), Float64()
        # the command -> next state path is every slot's critical path: served by node_main's lean loop,
        # and so is the watchdog, which publishes too (one thread for both)
        hot_path = enable_hot_path(self)
        self.create_subscription(Int32, "command", self._on_command, RELIABLE, callback_group=hot_path)
        self.started = False
        self.finished = False
        self.state_held = False  # a slot stepped while paused: its state waits
        self.resends = 0
        self.last_publish = time.monotonic()
        self.started_at = self.finished_at = 0.0
        # the simulator makes /clock: under use_sim_time its own ROS clock would wait for itself
        steady = SteadyClock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.05, self._watchdog, callback_group=hot_path, clock=steady)
        self.create_timer(1.0, self._publish_status, clock=steady)

    def _stamp(self) -> None:
        # Slot k is stamped (k + 1) slots (a zero stamp reads as "no stamp" downstream), plus 1 ns per
        # re-send: a re-sent state is a new state to every listener, so each answers it once.
        sec, nanosec = divmod((self.env.slot + 1) * self.slot_ns + self.resends, 1_000_000_000)
        for stamp in (self.state_msg.header.stamp, self.clock_msg.clock):
            stamp.sec, stamp.nanosec = sec, nanosec

    def _publish_state(self) -> None:
        self._stamp()
        self.clock_pub.publish(self.clock_msg)
        self.state_msg.position = [float(q) for q in self.queues]
        self.state_pub.publish(self.state_msg)
        self.last_publish = time.monotonic()

    def _watchdog(self) -> None:
        self._watch(self.get_parameter("min_subscribers").value, self.get_parameter("resend_period").value,
                    lambda: f"slot {self.env.slot}")

    def _on_command(self, msg: Int32) -> None:
        if not self.started or self.finished:
            return
        try:
            reward, self.queues = self.env.step(int(msg.data))
        except ValueError as error:
            self.get_logger().warn(f"ignored command: {error}", throttle_duration_sec=5.0)
            return
        self.reward_msg.data = float(reward)
        self.reward_pub.publish(self.reward_msg)
        self.resends = 0
        max_steps = self.get_parameter("max_steps").value
        if max_steps and self.env.slot >= max_steps:
            self.finished = True
            self.finished_at = time.monotonic()
            counts = ", ".join(f"{p.topic} {p.count}" for p in self.published)
            self.get_logger().info(f"finished {self.env.slot} slots; published {counts}")
            self._publish_status()
            return
        if self.gate.paused:
            self.state_held = True
            return
        self._publish_state()

    def _publish_status(self) -> None:
        wall = ((self.finished_at if self.finished else time.monotonic()) - self.started_at) if self.started else 0.0
        phase = "finished" if self.finished else self.gate.phase()
        status = simulator_status(self.get_fully_qualified_name(), self.published, phase, {
            "slots": self.env.slot, "sim_seconds": repr(self.env.slot * self.slot_ns * 1e-9),
            "wall_seconds": repr(wall)})
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.clock_msg.clock
        self.status_pub.publish(array)


    def done(self) -> bool:
        """Ready to exit: finished half a second ago, so the last reward and status reached every subscriber."""
        return (self.finished and self.get_parameter("exit_when_done").value
                and time.monotonic() - self.finished_at > 0.5)


def main(args: list[str] | None = None) -> None:
    run_node(QueueSimNode, args, done=QueueSimNode.done)


if __name__ == "__main__":
    main()
