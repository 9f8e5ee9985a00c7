"""A one-hot fixed mixture whose controller starts late, over DDS: the mixer stays up, forwards nothing, then
forwards that controller once it speaks.

The mixer (timer mode, 50 Hz, algorithm fixed, fixed_probabilities [0, 1, 0]) and controllers c0 and c2
start first; c1, the only one with positive probability, starts once the mixer reports c0 and c2 fresh
and counts ticks that had nothing to forward (`zero_probability_ticks`). Before, the first such tick
raised "no controller is available" out of the timer and the mixer process exited. Each controller
publishes its own constant, so a forwarded value names its source.

The forwarding is seen first (c1's value arrives); then what came before is read from the records:
no command at all before c1 started, none of c0 or c2 ever, `mixer/active` idle until c1 and `mixture`
after, the silent ticks counted, every forwarded message labelled on `mixer/forwarded` with its tick,
its decision and controller 1, and no exception caught by the mixer's callback guard.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from requirements import require

require("rclpy")
from mixer_dds_harness import RELIABLE, Harness, controller, mixer  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402

pytestmark = pytest.mark.ros

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_the_mixer_waits_for_its_one_hot_controller_without_dying(ros_domain_id: int, tmp_path: Path) -> None:
    harness = Harness(ros_domain_id)
    active: list[tuple[float, str]] = []
    forwarded: list[tuple[float, dict[str, float]]] = []
    harness.node.create_subscription(String, "mixer/active", lambda m: active.append((time.monotonic(), m.data)),
                                     LATCHED)

    def on_forwarded(msg: Float64MultiArray) -> None:
        forwarded.append((time.monotonic(), dict(zip(msg.layout.dim[0].label.split(","), msg.data, strict=True))))

    harness.node.create_subscription(Float64MultiArray, "mixer/forwarded", on_forwarded, RELIABLE)
    mix = mixer(ros_domain_id, tmp_path, {"controllers": "[c0,c1,c2]", "fixed_probabilities": "[0.0, 1.0, 0.0]"})
    processes = [mix, controller("c0", 0, ros_domain_id, tmp_path), controller("c2", 2, ros_domain_id, tmp_path)]
    try:
        harness.ready_to_forward(["c0", "c2"])
        harness.wait_for(lambda: int(harness.diagnostic("zero_probability_ticks") or 0) >= 50, 15.0,
                         "50 ticks with nothing of positive probability to forward")
        assert mix.alive(), "the mixer died on its own mixture"
        before = harness.diagnostics_since(time.monotonic())
        started = time.monotonic()
        processes.append(controller("c1", 1, ros_domain_id, tmp_path))
        harness.wait_for_values({1}, since=started, timeout=20.0)
        harness.ticking(50)  # it keeps forwarding: the last diagnostics below come from a running mixer
        after = harness.diagnostics_since(time.monotonic())
        assert mix.alive()

        with harness.lock:
            commands = list(harness.commands)
        assert {value for _, value in commands} == {1}, "only c1, the one-hot controller, is ever forwarded"
        assert min(t for t, _ in commands) > started, "nothing was forwarded before c1 started"
        assert int(before["forwarded"]) == 0 and int(before["ticks"]) >= 50
        assert int(before["silent_ticks"]) == int(before["ticks"]) >= int(before["zero_probability_ticks"]) >= 50
        assert before["fresh_c0"] == before["fresh_c2"] == "True" and before["fresh_c1"] == "False"
        assert int(after["forwarded"]) >= 50 and after["callback_errors"] == before["callback_errors"] == "0"
        assert after["stale_forwarded"] == "0"
        states = [(t, state) for t, state in active]
        assert states[0][1] == "idle" and all(state == "idle" for t, state in states if t < started)
        assert states[-1][1] == "mixture"
        assert forwarded and all(label["controller"] == 1.0 for _, label in forwarded)
        decisions = [label["decision"] for _, label in forwarded]
        assert decisions == sorted(decisions) and len(forwarded) >= 0.9 * len(commands)
        assert "Traceback" not in (tmp_path / "mixer.log").read_text(errors="replace")
    finally:
        for process in processes:
            process.stop()
        harness.close()
