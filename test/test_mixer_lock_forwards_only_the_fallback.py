"""twist_mux-style locks over DDS: while a lock is engaged only the fallback is forwarded and
nothing is learned; released, mixing resumes. A lock never heard, or silent for longer than
lock_timeout, is engaged (a dead-man switch that has not checked in).
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
from mixer_dds_harness import Harness, controller, domain_for, mixer  # noqa: E402

pytestmark = pytest.mark.ros

LOCK_TIMEOUT = 0.5
SETTLE = 0.25  # a lock message's way to the mixer plus the commands already in flight to us


def test_lock_engaged_forwards_only_fallback_and_released_resumes_mixing(tmp_path: Path) -> None:
    domain = domain_for(2)
    harness = Harness(domain, locks=["estop"])
    processes = [controller(f"c{i}", i, domain, tmp_path) for i in range(3)]
    processes.append(
        mixer(
            domain,
            tmp_path,
            {
                "controllers": "[c0,c1,c2]",
                "fallback_controller": "c0",
                "locks": "[estop]",
                "lock_timeout": str(LOCK_TIMEOUT),
            },
        )
    )
    try:
        # never heard: engaged from the start
        harness.wait_for_values({0}, since=0.0, timeout=20.0)
        time.sleep(1.0)
        assert harness.values_between(0.0) == {0}, "a lock never heard must hold the mixer on the fallback"
        assert harness.diagnostic("lock_estop") == "engaged"

        harness.lock_values["estop"] = False
        released = time.monotonic()
        harness.wait_for_values({1, 2}, since=released, timeout=5.0)

        harness.lock_values["estop"] = True
        engaged = time.monotonic()
        first = harness.diagnostics_since(engaged + SETTLE)
        assert first["locked"] == "True" and first["lock_estop"] == "engaged"
        time.sleep(1.5)
        assert harness.values_between(engaged + SETTLE) == {0}, "an engaged lock must forward only the fallback"
        later = harness.diagnostics_since(time.monotonic())
        assert int(later["locked_ticks"]) > int(first["locked_ticks"])
        assert int(later["transitions"]) == int(first["transitions"]), "nothing is learned while locked"
        learned_before = int(later["transitions"])

        harness.lock_values["estop"] = False
        released = time.monotonic()
        harness.wait_for_values({1, 2}, since=released, timeout=5.0)
        time.sleep(1.0)
        assert int(harness.diagnostics_since(time.monotonic())["transitions"]) > learned_before, "learning resumes"

        harness.lock_values["estop"] = None  # its publisher goes silent: timed out = engaged
        silent = time.monotonic()
        time.sleep(LOCK_TIMEOUT + 1.0)
        assert harness.values_between(silent + LOCK_TIMEOUT + SETTLE) == {0}, "a timed-out lock must engage"
        assert harness.diagnostic("stale_forwarded") == "0"
    finally:
        for process in reversed(processes):
            process.stop()
        harness.close()
