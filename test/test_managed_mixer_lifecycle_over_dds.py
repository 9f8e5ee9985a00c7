"""The mixer as a managed node, driven over DDS through its lifecycle services as `ros2 lifecycle set`
drives it: unconfigured and inactive it forwards nothing (with inactive_fallback only its twist_mux
inputs: here a fallback input below the mixture) and learns nothing; deactivate/activate keeps the
learned weights; shutdown writes the checkpoint.

Real processes: two queue_controllers (c0 always answers 0, c1 always 1) and a timer-mode mixer
started with autostart:=false; the test process publishes state and reward at 50 Hz.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from requirements import require

require("rclpy")

from lifecycle_msgs.msg import Transition  # noqa: E402
from lifecycle_msgs.srv import ChangeState, GetState  # noqa: E402
from mixer_dds_harness import Harness, controller, mixer  # noqa: E402

from improper_ros.core.checkpoint import load_checkpoint  # noqa: E402
from improper_ros.experiments.demos.ros_processes import stop_all  # noqa: E402

pytestmark = pytest.mark.ros
LEARNING_RATE = 0.05
EXPLORATION = 0.05
SETTLE = 0.5  # a transition's effect reaching us, plus commands already in flight (a loaded machine)
TICKS = 75  # mixer ticks over which "nothing forwarded" is watched (1.5 s of states)


class Lifecycle:
    def __init__(self, harness: Harness) -> None:
        self.harness = harness
        self.change = harness.node.create_client(ChangeState, "/mixer/change_state")
        self.get = harness.node.create_client(GetState, "/mixer/get_state")

    def state(self) -> str:
        return self.harness._call(self.get, GetState.Request()).current_state.label

    def set(self, label: str) -> float:
        """Like `ros2 lifecycle set /mixer <label>`; returns when the mixer answered."""
        request = ChangeState.Request(transition=Transition(label=label))
        assert self.harness._call(self.change, request).success, f"transition {label} refused"
        return time.monotonic()


def _thetas(values: dict[str, str]) -> list[float]:
    return [float(values["theta_c0"]), float(values["theta_c1"])]


def test_lifecycle_gates_forwarding_and_learning_keeps_weights_and_checkpoints(
    ros_domain_id: int, tmp_path: Path
) -> None:
    checkpoint = tmp_path / "mixer.json"
    harness = Harness(ros_domain_id)
    processes = [controller(f"c{i}", i, ros_domain_id, tmp_path) for i in range(2)]
    processes.append(mixer(ros_domain_id, tmp_path, {
        "controllers": "[c0,c1]", "autostart": "false", "algorithm": "exp3",
        # the twist_mux way to a fallback: an input below the mixture, on c1's topic
        "mixture_priority": "10", "topics.fallback.topic": "controllers/c1/command",
        "topics.fallback.timeout": "0.5", "topics.fallback.priority": "1",
        "exp3_learning_rate": str(LEARNING_RATE), "exp3_exploration": str(EXPLORATION),
        "checkpoint_path": str(checkpoint), "checkpoint_period": "100000",
    }))
    lifecycle = Lifecycle(harness)
    try:
        assert lifecycle.state() == "unconfigured"
        harness.wait_for(lambda: harness.diagnostic("lifecycle"), 10.0, "diagnostics of the unconfigured mixer")
        # nothing was forwarded yet, so the positive signal is that it could be: the mixer hears both
        # controllers, its output is matched, and it ticks while the absence is watched
        harness.ready_to_forward(["c0", "c1"])
        _, watched = harness.ticking(TICKS)
        assert harness.values_between(0.0, watched) == set(), "an unconfigured mixer must forward nothing"

        configured = lifecycle.set("configure")
        assert lifecycle.state() == "inactive"
        harness.ready_to_forward(["c0", "c1"])
        _, watched = harness.ticking(TICKS)
        assert harness.values_between(0.0, watched) == set(), "an inactive mixer must forward nothing"
        assert not checkpoint.exists()

        activated = lifecycle.set("activate")
        assert lifecycle.state() == "active"
        harness.wait_for_values({0, 1}, since=activated, timeout=10.0)
        harness.wait_for(lambda: harness.learning and harness.learning[-1][1]["steps"] >= 50, 10.0, "50 EXP3 steps")

        deactivated = lifecycle.set("deactivate")
        assert lifecycle.state() == "inactive"
        held = harness.diagnostics_since(deactivated + SETTLE, timeout=6.0)
        _, watched = harness.ticking(TICKS)  # it forwarded {0, 1} just before
        assert harness.values_between(deactivated + SETTLE, watched) == set(), "deactivated: nothing forwarded"
        later = harness.diagnostics_since(time.monotonic(), timeout=6.0)
        assert later["steps"] == held["steps"] and _thetas(later) == _thetas(held), "nothing learned while inactive"
        assert later["transitions"] == held["transitions"]
        held_theta, held_steps = _thetas(held), int(held["steps"])
        assert held_steps >= 50 and held_theta != [0.0, 0.0], "EXP3 learned something before the deactivate"

        assert harness.set_parameter("inactive_fallback", True) == (True, "")
        fallback_on = time.monotonic()
        harness.wait_for_values({1}, since=fallback_on, timeout=5.0)
        _, watched = harness.ticking(TICKS)
        assert harness.values_between(fallback_on + SETTLE, watched) == {1}, "inactive with inactive_fallback: only c1"
        assert harness.diagnostics_since(time.monotonic(), timeout=6.0)["steps"] == held["steps"]

        reactivated = lifecycle.set("activate")
        harness.wait_for_values({0, 1}, since=reactivated, timeout=10.0)
        with harness.lock:
            resumed = next(values for t, values in harness.learning if t > reactivated)
        # weights kept: the learner continues from the held weights, at most its updates since away
        # (an EXP3 update moves a log-weight by at most learning_rate / p, p >= exploration / 2)
        updates = int(resumed["steps"]) - held_steps
        assert updates >= 0, "the step count restarted: the learner was rebuilt"
        bound = updates * LEARNING_RATE / (EXPLORATION / 2)
        moved = max(abs(a - b) for a, b in zip(_thetas(resumed), held_theta, strict=True))
        assert moved <= bound + 1e-12, (moved, bound)
        # learning resumed: a step after the held ones, before the shutdown checkpoints it (asserted below)
        harness.wait_for(lambda: harness.learning and harness.learning[-1][1]["steps"] > held_steps, 10.0,
                         "an EXP3 step after the reactivation")

        shut_down = lifecycle.set("shutdown")
        assert lifecycle.state() == "finalized"
        final = harness.diagnostics_since(shut_down + SETTLE, timeout=6.0)
        saved = load_checkpoint(checkpoint)
        assert saved is not None, "shutdown must write the checkpoint"
        assert saved["learner"]["log_weights"] == pytest.approx(_thetas(final), abs=1e-12)
        assert saved["learner"]["steps"] == int(final["steps"]) > held_steps
        harness.wait_for_values({1}, since=shut_down + SETTLE, timeout=5.0)  # the fallback still forwards
        _, watched = harness.ticking(TICKS)
        assert harness.values_between(shut_down + SETTLE, watched) == {1}, "finalized: only the fallback"
        assert configured < activated < deactivated < reactivated < shut_down
    finally:
        harness.close()
        stop_all(processes)
