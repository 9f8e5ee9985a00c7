"""cartpole_sim: the pybullet cartpole as a lock-step ROS simulator.

One physics step (dt) per `command` (std_msgs/Float64, newtons along +x)
received. For every step it publishes, in this order: `/clock` advanced by dt,
`reward` (std_msgs/Float64, r_t of the step), `truncated` (std_msgs/Bool, true
when the step limit cut the episode: a time limit, not a terminal state), `done`
(std_msgs/Bool, true when the step ended the episode by a fall or the step
limit, as before; a fall is a termination: done and not truncated) and `state`
(sensor_msgs/JointState, names ['x', 'theta'], positions, velocities, and the
applied force as effort of 'x'). After a done step the episode is reset and
`state` carries s_0 of the next episode. `~/reset` (std_srvs/Trigger) starts a
new episode at once.

Stamps: the state after step k is stamped (k + 1) dt (a zero stamp reads as
"no stamp" downstream) plus 1 ns per re-send of it. The first state goes out
once `min_subscribers` nodes listen to `state` and someone publishes
`command`; a state that no command answered within `kick_period` seconds is
re-sent with a new stamp, so every listener answers it once (controllers
ignore a repeated stamp, and the mixer pairs their answers by counting).
Keep `kick_period` above the mixer's command_timeout.

`stop_after` > 0 ends the run after that many steps: the last step's reward,
done and state are still published (so its transition is learned), later
commands are ignored, and with `exit_when_done` the process exits.

The first state also waits for `paused` to be false and for every subscription
the graph shows to be matched (nodes/start_gate.py); while `paused` no new
state goes out. Every second, and once more with the final state,
/diagnostics carries the messages published per topic
(nodes/publication_counts.py).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import FloatingPointRange, IntegerRange
from rclpy.clock import Clock as SteadyClock
from rclpy.clock import ClockType
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64
from std_srvs.srv import Trigger

from improper_ros.envs.cartpole_urdf import URDF_FILES, find_urdf
from improper_ros.nodes.checked_parameters import CheckedParameters
from improper_ros.nodes.hot_path import enable_hot_path
from improper_ros.nodes.lock_step import LockStepSimulator
from improper_ros.nodes.node_main import run_node
from improper_ros.nodes.parameter_declaration import declare
from improper_ros.nodes.publication_counts import RECORDED_QOS, CountedPublisher, simulator_status
from improper_ros.nodes.start_gate import StartGate

# lock-step: every command must produce exactly one step, so nothing may be dropped
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def _float_range(low: float, high: float) -> list[FloatingPointRange]:
    return [FloatingPointRange(from_value=low, to_value=high, step=0.0)]


def _urdf_problem(value: str) -> str | None:
    try:
        find_urdf(value)
    except FileNotFoundError:
        return "no bundled URDF of that name and no such file"
    return None


def _q_diag_problem(value: list[float]) -> str | None:
    return None if len(value) == 4 and min(value) >= 0.0 else "not 4 non-negative numbers"


class CartpoleSimNode(CheckedParameters, LockStepSimulator):
    def __init__(self) -> None:
        super().__init__("cartpole_sim")
        self._declare(
            "urdf", "gym", "gym (l=0.5 m), paper (l=1 m) or a URDF file path",
            check=_urdf_problem, constraints=f"{', '.join(URDF_FILES)} or the path of an existing URDF file",
        )
        self._declare("dt", 0.02, "seconds of simulated time per command", _float_range(1e-4, 1.0))
        self._declare(
            "substeps", 5, "physics steps per dt", integer_range=[IntegerRange(from_value=1, to_value=100, step=1)]
        )
        self._declare(
            "max_steps",
            500,
            "steps before the episode is truncated and reset",
            integer_range=[IntegerRange(from_value=1, to_value=10**9, step=1)],
        )
        self._declare("theta_limit_deg", 12.0, "fall when |theta| exceeds this", _float_range(0.1, 90.0))
        self._declare("x_limit", 2.4, "fall when |x| exceeds this (m)", _float_range(0.01, 15.0))
        self._declare("initial_range", 0.05, "s_0 ~ U(-range, range)^4", _float_range(0.0, 1.0))
        self._declare("fall_penalty", 100.0, "subtracted from the reward of a falling step", _float_range(0.0, 1e9))
        self._declare("force_limit", 0.0, "clip |force| to this (N); 0 means no limit", _float_range(0.0, 1e6))
        self._declare("actuator_noise_std", 0.0, "N(0, std^2) newtons added to each force", _float_range(0.0, 1e3))
        self._declare(
            "process_noise_std", 0.0, "N(0, std^2) added to both velocities per step", _float_range(0.0, 10.0)
        )
        self._declare(
            "q_diag", [1.0, 1.0, 10.0, 1.0], "diagonal of Q in -(x^T Q x + R u^2)",
            check=_q_diag_problem, constraints="4 non-negative numbers",
        )
        self._declare("r", 0.1, "R in -(x^T Q x + R u^2)", _float_range(0.0, 1e6))
        self._declare(
            "seed",
            0,
            "seed of initial states and noise",
            integer_range=[IntegerRange(from_value=0, to_value=2**31 - 1, step=1)],
        )
        self._declare("gui", False, "open the pybullet GUI")
        self._declare(
            "kick_period", 2.0, "re-send an unanswered state, with a new stamp, after this long (s)",
            _float_range(0.01, 60.0),
        )
        self._declare(
            "min_subscribers", 1, "state subscribers to wait for before the first state",
            integer_range=[IntegerRange(from_value=0, to_value=1000, step=1)],
        )
        self._declare(
            "stop_after", 0, "stop after this many steps in total; 0 runs forever",
            integer_range=[IntegerRange(from_value=0, to_value=10**12, step=1)],
        )
        self._declare("exit_when_done", True, "exit the process once stop_after steps are done")

        # imported once the parameters passed: pybullet prints its build banner on import
        from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv

        p = self._value
        force_limit = p("force_limit")
        config = CartpoleConfig(
            urdf=p("urdf"),
            dt=p("dt"),
            substeps=p("substeps"),
            max_steps=p("max_steps"),
            theta_limit=math.radians(p("theta_limit_deg")),
            x_limit=p("x_limit"),
            initial_range=p("initial_range"),
            fall_penalty=p("fall_penalty"),
            force_limit=force_limit if force_limit > 0.0 else None,
            actuator_noise_std=p("actuator_noise_std"),
            process_noise_std=p("process_noise_std"),
            gui=p("gui"),
        )
        q_diag = np.asarray(p("q_diag"), dtype=float)
        self.env = CartpoleEnv(config, q=np.diag(q_diag), r=p("r"), seed=p("seed"))
        self.total_steps = 0
        self.episodes = 0
        self.started = False
        self.finished = False
        self.final_published = False
        self.finished_at = 0.0
        self.resends = 0
        self.stop_after = int(p("stop_after"))

        counted = CountedPublisher.create
        self.clock_pub = counted(self, Clock, "/clock", RELIABLE)
        self.reward_pub = counted(self, Float64, "reward", RECORDED_QOS)
        self.done_pub = counted(self, Bool, "done", RECORDED_QOS)
        self.truncated_pub = counted(self, Bool, "truncated", RECORDED_QOS)
        self.state_pub = counted(self, JointState, "state", RECORDED_QOS)
        self.published = [self.clock_pub, self.state_pub, self.reward_pub, self.done_pub, self.truncated_pub]
        self.status_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.gate = StartGate(self, self.published, self._start)
        self.state_held = False  # a step made while paused: its state waits
        self.started_at = 0.0
        # command -> step -> state is every step's critical path: node_main's lean loop serves it, and the
        # kick timer that re-sends states; ~/reset and the final state go through the executor
        hot_path = enable_hot_path(self)
        self.create_subscription(Float64, "command", self._on_command, RELIABLE, callback_group=hot_path)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.state = self.env.reset()
        self.last_force = 0.0
        self.kick_period = float(p("kick_period"))
        self.last_publish = time.monotonic()
        # re-filled for every step instead of rebuilt
        self.state_msg = JointState(name=["x", "theta"])
        self.clock_msg, self.reward_msg, self.done_msg, self.truncated_msg = Clock(), Float64(), Bool(), Bool()
        # the simulator makes /clock: under use_sim_time its own ROS clock would wait for itself
        self.steady = SteadyClock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(min(0.05, self.kick_period / 2.0), self._kick, callback_group=hot_path, clock=self.steady)
        self.create_timer(1.0, self._publish_status, clock=self.steady)

    def _declare(self, name: str, default: Any, description: str, *ranges: Any, **keyword_ranges: Any) -> None:
        # every simulator parameter needs a restart to take effect
        declare(self, name, default, description, *ranges, read_only=True, **keyword_ranges)

    def _value(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _stamp(self, stamp: TimeMsg) -> TimeMsg:
        """Set `stamp` to the current step's time (see the module docstring) and return it."""
        nanoseconds = round((self.total_steps + 1) * self.env.config.dt * 1e9) + self.resends
        stamp.sec, stamp.nanosec = divmod(nanoseconds, 1_000_000_000)
        return stamp

    def _publish_state(self) -> None:
        x, x_dot, theta, theta_dot = (float(v) for v in self.state)
        msg = self.state_msg
        self._stamp(msg.header.stamp)
        msg.position = [x, theta]
        msg.velocity = [x_dot, theta_dot]
        msg.effort = [self.last_force, 0.0]
        self.state_pub.publish(msg)
        self.last_publish = time.monotonic()

    def _kick(self) -> None:
        self._watch(max(int(self._value("min_subscribers")), 1), self.kick_period,
                    lambda: f"step {self.total_steps + 1}")

    def _on_command(self, msg: Float64) -> None:
        if not self.started or self.finished:
            return
        force = float(msg.data)
        if not math.isfinite(force):
            self.get_logger().warning(f"ignoring non-finite command {force}")
            return
        self.state, reward, fell, truncated = self.env.step(force)
        self.last_force = force
        self.total_steps += 1
        self.resends = 0
        done = fell or truncated
        if done:
            self.episodes += 1
            self.state = self.env.reset()
        # reward and done before the state of the same step: whoever pairs them
        # has both in hand when the state arrives
        self._stamp(self.clock_msg.clock)
        self.clock_pub.publish(self.clock_msg)
        self.reward_msg.data = float(reward)
        self.reward_pub.publish(self.reward_msg)
        self.truncated_msg.data = bool(truncated)
        self.truncated_pub.publish(self.truncated_msg)
        self.done_msg.data = bool(done)
        self.done_pub.publish(self.done_msg)
        if self.stop_after and self.total_steps >= self.stop_after:
            self.finished = True
            self.get_logger().info(f"finished {self.total_steps} steps, {self.episodes} episodes ended")
            # the last state a little later, so its listeners surely have the last reward and done
            # first: whatever they log when it arrives then covers every step
            self._final_timer = self.create_timer(0.2, self._publish_final_state, clock=self.steady)
            return
        if self.gate.paused:
            self.state_held = True
            return
        self._publish_state()

    def _publish_final_state(self) -> None:
        self._final_timer.cancel()
        self._publish_state()
        self.final_published = True
        self.finished_at = time.monotonic()
        counts = ", ".join(f"{p.topic} {p.count}" for p in self.published)
        self.get_logger().info(f"published {counts}")
        self._publish_status()

    def _publish_status(self) -> None:
        end = self.finished_at if self.final_published else time.monotonic()
        wall = end - self.started_at if self.started else 0.0
        phase = "finished" if self.final_published else self.gate.phase()
        status = simulator_status(self.get_fully_qualified_name(), self.published, phase, {
            "steps": self.total_steps, "sim_seconds": repr(self.total_steps * self.env.config.dt),
            "wall_seconds": repr(wall)})
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.clock_msg.clock
        self.status_pub.publish(array)

    def done(self) -> bool:
        """Ready to exit: the last state went out half a second ago, so every subscriber has it."""
        return (
            self.final_published
            and self.get_parameter("exit_when_done").value
            and time.monotonic() - self.finished_at > 0.5
        )

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.state = self.env.reset()
        self.episodes += 1
        self.resends += 1  # a new state for the same step count: a new stamp
        self._publish_state()
        response.success = True
        response.message = f"episode {self.episodes} started"
        return response

    def destroy_node(self) -> None:
        self.env.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    run_node(CartpoleSimNode, args, done=CartpoleSimNode.done)


if __name__ == "__main__":
    main()
