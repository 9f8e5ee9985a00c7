"""The mixer as a robot runs it, over DDS: a 20 Hz timer on sim time, TwistStamped controllers at their
own rates, a reward topic at another, and a joystick in twist_mux's layout at priority 100.

The test process is the robot side: `/clock` (sim time = the wall time it has been running, paused on
demand, as a paused simulator), a 25 Hz state, three controllers at 23, 31 and 17 Hz whose commands'
linear.x names them (1, 2, 3), a 13 Hz reward whose value is the sim time it was published at (less SIM_START), and a
joystick (linear.x 9) on joy_vel. The mixer process runs nac with hold_ticks 2 and use_sim_time.

Checks, in order:
- mixed: every controller is forwarded;
- the timer runs on /clock: while it is paused the mixer forwards nothing and does not tick;
- no stale command: once the mixer forwards a command stamped more than command_timeout (+ 0.1 s of
  receipt) after a stopped controller's last one, that controller is never forwarded again (judged
  on the stamps, in the mixer's output order, so the test's own receipt delays do not matter);
- learning happens; then the joystick's first message, sent while /clock stands still, is forwarded
  with no tick elapsed (within the issue's 2 ticks, whatever the machine's load), nothing of the
  mixture is forwarded while it lasts and no transition is learned; mixing and learning resume
  after its timeout;
- every /diagnostics report's latest learned transition carries a reward published during its own
  tick (or the one held from just before it): 13 Hz rewards do not slip against 20 Hz ticks (FIFO
  pairing would be seconds off). With the core switched to FIFO pairing this test failed in each of
  3 runs (hold_ticks 2 and 1), at the learning check already: transitions 29 -> 29, 31 -> 31 and
  63 -> 63 between two reports.

Measured (5 runs, load average 15-19 on 2 cores): the joystick forwarded 2.4-2.8 ms after it was
sent, 0 ticks; 11-12 reports, whose learned reward was published at worst 109 ms before its window's
start (bound HELD, 204 ms) and never after its end; windows of 34-53 ms of sim time (230 ms once,
the timer starved); 34.6-35.4 % of ticks without a reward message (1 - 13/20 = 35 %; bound 25-42 %);
19-38 s in all.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
from requirements import require

require("rclpy")
from dds_observer import ObserverNode, mixer_statuses  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import TwistStamped  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray  # noqa: E402
from waiting import wait_for  # noqa: E402

from improper_ros.experiments.demos.ros_processes import (  # noqa: E402
    NodeProcess,
    parameter_args,
    ros_environment,
    stop_all,
)

pytestmark = pytest.mark.ros

RATE_HZ = 20.0
TICK = 1.0 / RATE_HZ
CONTROLLERS = {"c1": (23.0, 1.0), "c2": (31.0, 2.0), "c3": (17.0, 3.0)}  # name: (Hz, linear.x)
REWARD_HZ, STATE_HZ, CLOCK_HZ, JOYSTICK_HZ = 13.0, 25.0, 200.0, 20.0
JOYSTICK = 9.0
COMMAND_TIMEOUT, JOYSTICK_TIMEOUT = 0.3, 0.5
SIM_START = 1000.0  # sim seconds at start: far from the wall clock, so a wall-clock timer would show
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
LATENCY = 0.02  # DDS and the 5 ms /clock step, on two loaded cores
# the oldest a held reward may be at its window's start: two reward periods and 50 ms (a late publisher)
HELD = 2.0 / REWARD_HZ + 0.05
RECEIPT = 0.1  # sim seconds the mixer may take to receive a controller's command (DDS, a loaded machine)


class Robot(ObserverNode):
    """/clock, state, controllers, reward and joystick, spun on a background thread."""

    def __init__(self, domain: int) -> None:
        super().__init__("robot", domain)
        self.paused = False
        self.sim = SIM_START
        self._last_wall = time.monotonic()
        self.stopped: set[str] = set()
        self.last_stamp: dict[str, float] = {}  # sim seconds of each controller's latest command
        self.joystick = False
        self.joystick_sent: list[float] = []
        self.commands: list[tuple[float, float, float]] = []  # (wall receipt, linear.x, sim stamp)
        self.reports: list[tuple[float, dict[str, str]]] = []
        n = self.node
        self.clock_pub = n.create_publisher(Clock, "/clock", 10)
        self.state_pub = n.create_publisher(Float64MultiArray, "state", 10)
        self.reward_pub = n.create_publisher(Float64, "reward", RELIABLE)
        self.joy_pub = n.create_publisher(TwistStamped, "joy_vel", 10)
        n.create_timer(1.0 / CLOCK_HZ, self._clock)
        n.create_timer(1.0 / STATE_HZ, lambda: self._running() and self.state_pub.publish(
            Float64MultiArray(data=[0.1, -0.2])))
        n.create_timer(1.0 / REWARD_HZ, lambda: self._running() and self.reward_pub.publish(
            Float64(data=self.sim - SIM_START)))
        n.create_timer(1.0 / JOYSTICK_HZ, self._joystick)
        for name, (hz, x) in CONTROLLERS.items():
            pub = n.create_publisher(TwistStamped, f"controllers/{name}/command", 10)
            n.create_timer(1.0 / hz, lambda name=name, pub=pub, x=x: self._command(name, pub, x))
        n.create_subscription(TwistStamped, "command", self._on_command, RELIABLE)
        n.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self.spin()

    def _running(self) -> bool:
        return not self.paused

    def _twist(self, x: float) -> TwistStamped:
        msg = TwistStamped()
        msg.header.stamp = self._sim_stamp()
        msg.twist.linear.x = x
        return msg

    def _sim_stamp(self):
        msg = Clock()
        msg.clock.sec = int(self.sim)
        msg.clock.nanosec = int((self.sim - int(self.sim)) * 1e9)
        return msg.clock

    def _clock(self) -> None:
        now = time.monotonic()
        if not self.paused:
            self.sim += now - self._last_wall
        self._last_wall = now
        self.clock_pub.publish(Clock(clock=self._sim_stamp()))

    def _command(self, name: str, pub, x: float) -> None:
        if self._running() and name not in self.stopped:
            pub.publish(self._twist(x))
            self.last_stamp[name] = self.sim

    def _joystick(self) -> None:
        if self.joystick:
            self.joy_pub.publish(self._twist(JOYSTICK))
            with self.lock:
                self.joystick_sent.append(time.monotonic())

    def _on_command(self, msg: TwistStamped) -> None:
        with self.lock:
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            self.commands.append((time.monotonic(), msg.twist.linear.x, stamp))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        with self.lock:
            self.reports += [(time.monotonic(), status) for status in mixer_statuses(msg)]

    def between(self, start: float, end: float = float("inf")) -> list[tuple[float, float]]:
        with self.lock:
            return [(t, x) for t, x, _ in self.commands if start <= t <= end]

    def stream(self) -> list[tuple[float, float]]:
        """What the mixer forwarded, in its order: (linear.x, the sim stamp the source gave it)."""
        with self.lock:
            return [(x, stamp) for _, x, stamp in self.commands]

    def report_after(self, since: float, timeout: float = 5.0) -> dict[str, str]:
        def first() -> dict[str, str] | None:
            with self.lock:
                return next((r for t, r in self.reports if t > since), None)

        return wait_for(first, timeout, "mixer diagnostics")


def start_mixer(domain: int, logs: Path) -> NodeProcess:
    parameters = {
        "use_sim_time": "true",
        "controllers": f"[{','.join(CONTROLLERS)}]",
        "command_type": "geometry_msgs/msg/TwistStamped",
        "use_stamped": "true",
        "state_type": "std_msgs/msg/Float64MultiArray",
        "tick": "timer",
        "rate_hz": str(RATE_HZ),
        "hold_ticks": "2",
        "reward_aggregation": "mean",
        "algorithm": "nac",
        "command_timeout": str(COMMAND_TIMEOUT),
        "topics.joystick.topic": "joy_vel",
        "topics.joystick.timeout": str(JOYSTICK_TIMEOUT),
        "topics.joystick.priority": "100",
    }
    return NodeProcess("mixer_node", parameter_args(parameters), domain, logs / "mixer.log", "mixer")


def test_timer_mixer_on_sim_time_mixes_drops_the_stale_and_yields_to_the_joystick(
    tmp_path: Path, ros_domain_id: int
) -> None:
    robot = Robot(ros_domain_id)
    mixer = start_mixer(ros_domain_id, tmp_path)
    try:
        # mixed: every controller forwarded
        wait_for(lambda: {x for _, x in robot.between(0.0)} >= {1.0, 2.0, 3.0}, 20.0, "all three controllers forwarded")

        # sim time drives the ticks: first they advance, then a paused /clock stops them
        running = robot.report_after(time.monotonic())
        later = robot.report_after(time.monotonic())
        assert int(later["ticks"]) > int(running["ticks"])
        robot.paused = True
        paused_at = time.monotonic()
        first = robot.report_after(paused_at + 0.1)
        second = robot.report_after(time.monotonic())
        robot.paused = False
        assert first["ticks"] == second["ticks"], "the mixer ticked while /clock stood still"
        assert robot.between(paused_at + 2 * TICK, time.monotonic() - 0.01) == [], "forwarded while paused"

        # a controller that stops is not forwarded after its timeout, judged in sim time by the stamps the
        # mixer passes on: once it forwards a command published RECEIPT + the timeout after c3's last, c3 is gone
        wait_for(lambda: 3.0 in {x for _, x in robot.between(time.monotonic() - 0.5)}, 10.0, "c3 forwarded again")
        robot.stopped.add("c3")
        time.sleep(0.05)  # a timer callback already running may still send one
        c3_last = robot.last_stamp["c3"]
        time.sleep(1.5)
        stream = robot.stream()
        later = next(i for i, (x, stamp) in enumerate(stream) if stamp > c3_last + COMMAND_TIMEOUT + RECEIPT)
        assert 3.0 not in {x for x, _ in stream[later:]}, "c3 forwarded after its timeout"
        before = robot.report_after(time.monotonic())
        assert before["fresh_c3"] == "False" and before["stale_forwarded"] == "0"

        # learning happens ...
        learning = robot.report_after(time.monotonic())
        assert int(learning["transitions"]) > int(before["transitions"]) > 0
        # ... the joystick's first message comes while /clock stands still: it must win in zero ticks of the
        # mixer's own time (whatever the load), and it wins on: nothing of the mixture, nothing learned
        robot.paused = True
        time.sleep(0.1)
        paused_sim, forwarded = robot.sim, len(robot.stream())
        robot.joystick = True
        wait_for(lambda: JOYSTICK in {x for x, _ in robot.stream()[forwarded:]}, 5.0, "the joystick forwarded")
        assert robot.sim == paused_sim, "sim time moved: the check needs it still"
        robot.paused = False
        first_sent = robot.joystick_sent[0]
        during = robot.report_after(first_sent + 0.3)
        held = robot.report_after(time.monotonic())
        time.sleep(0.5)
        robot.joystick = False
        time.sleep(1.0 / JOYSTICK_HZ)
        last_sent = robot.joystick_sent[-1]
        stream = robot.stream()
        first_joy = next(i for i, (x, _) in enumerate(stream[forwarded:], forwarded) if x == JOYSTICK)
        last_joy = max(i for i, (x, _) in enumerate(stream) if x == JOYSTICK)
        assert {x for x, _ in stream[first_joy: last_joy + 1]} == {JOYSTICK}, "the mixture forwarded mid-joystick"
        assert held["mixture"] == "overridden by joystick"
        assert int(held["transitions"]) == int(during["transitions"]), "learned while the joystick won"
        assert int(held["overridden_ticks"]) > int(during["overridden_ticks"])

        # mixing and learning resume after the joystick's timeout
        wait_for(lambda: {x for _, x in robot.between(last_sent + JOYSTICK_TIMEOUT)} >= {1.0, 2.0}, 5.0,
                 "mixing to resume")
        after = robot.report_after(time.monotonic() + 0.5)
        assert int(after["transitions"]) > int(held["transitions"])

        # every report's latest learned transition carries a reward of its own tick (13 Hz against 20 Hz)
        with robot.lock:
            reports = [r for _, r in robot.reports if "last_learned_window" in r]
        samples = []
        for report in reports:
            start, end = (float(v) for v in report["last_learned_window"].split(","))
            samples.append((start, end, SIM_START + float(report["last_learned_reward"])))
        assert len({s for s, _, _ in samples}) >= 5, samples  # 1 Hz reports; repeats while paused or held
        for start, end, reward in samples:
            assert start < end  # about a tick; a timer starved on a loaded machine makes one longer (230 ms seen)
            assert start - HELD <= reward <= end + LATENCY, (start, end, reward)
        empty = int(after["ticks_without_reward"]) / int(after["ticks"])
        assert 0.25 < empty < 0.42, empty  # 1 - 13/20, less when a starved timer makes a long window
        assert after["reward_aggregation"] == "mean" and after["stale_forwarded"] == "0"
    finally:
        robot.close()
        stop_all([mixer])


def test_an_unknown_reward_aggregation_is_one_fatal_line_and_exit_2(ros_domain_id: int) -> None:
    args = parameter_args({"controllers": "[c1,c2]", "tick": "timer", "reward_aggregation": "median"})
    result = subprocess.run([sys.executable, "-m", "improper_ros.nodes.mixer_node", "--ros-args", *args],
                            env=ros_environment(ros_domain_id), capture_output=True, text=True, timeout=60)
    output = (result.stdout + result.stderr).strip()
    assert result.returncode == 2 and len(output.splitlines()) == 1, output
    assert output.startswith("[FATAL] ") and "reward_aggregation 'median' is not one of mean, sum, latest" in output
