"""Parameters of a running mixer through its SetParameters service: invalid values are rejected
with a reason and the old values stay; valid live changes (step size, algorithm fixed with
fixed_probabilities, removing and adding a controller) take effect without a restart.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from requirements import require

require("rclpy")
from mixer_dds_harness import Harness, controller, domain_for, mixer  # noqa: E402

pytestmark = pytest.mark.ros

SETTLE = 0.3  # a parameter change plus the commands already in flight to us

INVALID = [
    ("actor_step_size", -0.1),
    ("critic_step_size", 0.0),
    ("algorithm", "sarsa"),
    ("fixed_probabilities", [0.5, 0.6, 0.1]),
    ("fixed_probabilities", [0.5, 0.5]),
    ("mixture_priority", 0),  # twist_mux's priority 0 never wins
    ("mixture_priority", 256),
    ("hold_ticks", 5),  # read-only: the learner's discount depends on it
    ("command_limits", [1.0, -1.0]),
    ("controllers", ["c0", "c0"]),
    ("controller_timeouts", ["c9:1.0"]),
    ("tick", "state"),  # read-only: needs a restart
    ("critic_iterations", 100000),  # whole_cycle: 25 * 100000 + 50 rows in one cycle, over max_cycle_rows
    ("max_cycle_rows", 10),  # the robust cycle holds 25 * 2 + 50
]


def test_invalid_values_rejected_and_live_changes_applied(tmp_path: Path) -> None:
    domain = domain_for(4)
    harness = Harness(domain)
    processes = [controller(f"c{i}", i, domain, tmp_path) for i in range(3)]
    processes.append(mixer(domain, tmp_path, {"controllers": "[c0,c1,c2]", "algorithm": "nac"}))
    try:
        harness.wait_for_values({0, 1, 2}, since=0.0, timeout=20.0)
        for name, value in INVALID:
            before = harness.get_parameter(name)
            ok, reason = harness.set_parameter(name, value)
            assert not ok and reason, f"{name}={value!r} must be rejected with a reason"
            assert harness.get_parameter(name) == before, f"{name} changed although rejected"
            if name in ("critic_iterations", "max_cycle_rows"):
                assert "a cycle would hold" in reason and "max_cycle_rows" in reason, reason

        assert harness.set_parameter("actor_step_size", 0.25) == (True, "")
        assert harness.get_parameter("actor_step_size") == 0.25
        assert harness.set_parameter("learning_enabled", False)[0]
        assert harness.set_parameter("command_timeout", 0.2)[0]
        assert harness.set_parameter("mixture_priority", 20)[0] and harness.get_parameter("mixture_priority") == 20

        assert harness.set_parameter("fixed_probabilities", [1.0, 0.0, 0.0])[0]
        assert harness.set_parameter("algorithm", "fixed")[0]
        switched = time.monotonic()
        time.sleep(1.0)
        assert harness.values_between(switched + SETTLE) == {0}, "fixed [1, 0, 0] forwards only c0"

        assert harness.set_parameter("fixed_probabilities", [0.0, 0.5, 0.5])[0]
        assert harness.set_parameter("controllers", ["c0", "c2"])[0]
        removed = time.monotonic()
        time.sleep(1.0)
        assert harness.values_between(removed + SETTLE) == {2}, "a removed controller is never forwarded"
        with harness.lock:
            labels = {label for t, _, label in harness.probabilities if t > removed + SETTLE}
        assert labels == {"c0,c2"}

        assert harness.set_parameter("controllers", ["c0", "c1", "c2"])[0]
        assert harness.set_parameter("fixed_probabilities", [0.0, 1.0, 0.0])[0]
        added = time.monotonic()
        harness.wait_for_values({1}, since=added, timeout=5.0)
        time.sleep(1.0)
        assert harness.values_between(added + SETTLE) == {1}, "an added controller is subscribed and mixed"

        assert harness.set_parameter("algorithm", "exp3")[0]
        assert harness.set_parameter("algorithm", "ac")[0]
        assert processes[-1].alive()
        assert harness.diagnostics_since(time.monotonic())["stale_forwarded"] == "0"
    finally:
        for process in reversed(processes):
            process.stop()
        harness.close()
