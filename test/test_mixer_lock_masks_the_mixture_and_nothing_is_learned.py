"""A twist_mux lock over the learned mixture, over DDS: while it is engaged nothing is forwarded
and nothing learned; released, mixing and learning resume. A lock with a timeout that was never
heard, or whose publisher went silent, is engaged (a dead-man switch that has not checked in).

The lock is declared in twist_mux's layout on the command line
(locks.estop.{topic, timeout, priority}); the mixture sits at mixture_priority 10 < 255.
Every "nothing forwarded" is watched over a counted number of mixer ticks, after a positive signal:
forwarding seen just before, or (before the first release) the mixer hearing every controller with
its output matched.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from requirements import require

require("rclpy")
from mixer_dds_harness import Harness, controller, domain_for, mixer  # noqa: E402

pytestmark = pytest.mark.ros

LOCK_TIMEOUT = 0.5
SETTLE = 0.25  # a lock message's way to the mixer plus the commands already in flight to us


def test_lock_masks_the_mixture_and_released_resumes_mixing(tmp_path: Path) -> None:
    domain = domain_for(2)
    harness = Harness(domain, locks=["estop"])
    processes = [controller(f"c{i}", i, domain, tmp_path) for i in range(3)]
    processes.append(
        mixer(
            domain,
            tmp_path,
            {
                "controllers": "[c0,c1,c2]",
                "mixture_priority": "10",
                "locks.estop.topic": "estop",
                "locks.estop.timeout": str(LOCK_TIMEOUT),
                "locks.estop.priority": "255",
            },
        )
    )
    try:
        # never heard: engaged from the start. Nothing could be forwarded yet, so the positive signal is
        # that it could: the mixer hears all three controllers, its output is matched, and it ticks
        start = harness.diagnostics_since(0.0, timeout=20.0)
        assert start["mixture"] == "masked by estop"
        harness.ready_to_forward(["c0", "c1", "c2"])
        _, watched = harness.ticking(50)
        assert harness.values_between(0.0, watched) == set(), "a lock never heard must hold the mixture off"
        assert harness.diagnostic("mixture") == "masked by estop" and int(harness.diagnostic("masked_ticks")) >= 50

        harness.lock_values["estop"] = False
        released = time.monotonic()
        harness.wait_for_values({0, 1, 2}, since=released, timeout=10.0)

        harness.lock_values["estop"] = True
        engaged = time.monotonic()
        first = harness.diagnostics_since(engaged + SETTLE)
        assert first["mixture"] == "masked by estop"
        _, watched = harness.ticking(75)  # forwarded just before: {0, 1, 2} came since the release
        assert harness.values_between(engaged + SETTLE, watched) == set(), "an engaged lock must mask the mixture"
        later = harness.diagnostics_since(time.monotonic())
        assert int(later["masked_ticks"]) > int(first["masked_ticks"])
        assert int(later["transitions"]) == int(first["transitions"]), "nothing is learned while masked"
        learned_before = int(later["transitions"])

        harness.lock_values["estop"] = False
        released = time.monotonic()
        harness.wait_for_values({0, 1, 2}, since=released, timeout=5.0)
        time.sleep(1.0)
        resumed = harness.diagnostics_since(time.monotonic())
        assert int(resumed["transitions"]) > learned_before, "learning resumes"
        assert resumed["mixture"] == "forwarding"

        harness.lock_values["estop"] = None  # its publisher goes silent: timed out = engaged
        silent = time.monotonic()
        harness.wait_for(lambda: harness.diagnostics_at > silent + LOCK_TIMEOUT
                         and harness.diagnostic("mixture") == "masked by estop", 5.0, "the timed-out lock engaged")
        _, watched = harness.ticking(50)  # forwarding resumed just before (asserted above)
        assert harness.values_between(silent + LOCK_TIMEOUT + SETTLE, watched) == set(), "a timed-out lock must engage"
        assert harness.diagnostic("stale_forwarded") == "0"
    finally:
        for process in reversed(processes):
            process.stop()
        harness.close()
