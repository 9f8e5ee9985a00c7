"""kill -9 the learning mixer and start it again: theta and the critic weights are those of the
last checkpoint, and at most checkpoint_period ticks of learning were lost.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
from requirements import require

require("rclpy")
from mixer_dds_harness import Harness, controller, domain_for, mixer  # noqa: E402

pytestmark = pytest.mark.ros

PERIOD = 25  # ticks: half a second at 50 Hz
LEARNING = {
    "algorithm": "nac",
    "actor_batch": "10",
    "critic_batch": "5",
    "critic_iterations": "1",
    "checkpoint_period": str(PERIOD),
}


def test_kill_9_then_restart_resumes_from_the_checkpoint(tmp_path: Path) -> None:
    domain = domain_for(3)
    checkpoint = tmp_path / "mixer.json"
    harness = Harness(domain)
    controllers = [controller(f"c{i}", i, domain, tmp_path) for i in range(2)]
    parameters = {**LEARNING, "controllers": "[c0,c1]", "checkpoint_path": str(checkpoint)}
    first = mixer(domain, tmp_path, parameters, "mixer-1.log")
    second = None
    try:
        harness.wait_for(
            lambda: harness.learning and harness.learning[-1][1]["steps"] > 4 * PERIOD, 30.0, "the mixer learning"
        )
        first.kill()
        with harness.lock:
            last_ticks = harness.learning[-1][1]["ticks"]
        saved = json.loads(checkpoint.read_text())
        assert saved["learner"]["steps"] > 0 and np.any(saved["learner"]["w"])
        assert 0 <= last_ticks - saved["ticks"] <= PERIOD, "more than checkpoint_period ticks of learning lost"

        harness.publish_rewards = False  # nothing to learn from: the restored values stay put
        restarted = time.monotonic()
        second = mixer(domain, tmp_path, parameters, "mixer-2.log")
        harness.wait_for(
            lambda: any(t > restarted for t, _ in harness.learning), 20.0, "the restarted mixer's first tick"
        )
        with harness.lock:
            resumed = next(values for t, values in harness.learning if t > restarted)
        np.testing.assert_allclose([resumed["theta_c0"], resumed["theta_c1"]], saved["learner"]["theta"])
        assert resumed["critic_norm"] == pytest.approx(np.linalg.norm(saved["learner"]["w"]))
        assert resumed["ticks"] > saved["ticks"], "tick counting continues from the checkpoint"

        assert harness.save()
        again = json.loads(checkpoint.read_text())
        assert again["learner"]["theta"] == saved["learner"]["theta"]
        assert again["learner"]["w"] == saved["learner"]["w"]
        assert again["learner"]["phase"] == saved["learner"]["phase"]
        assert again["learner"]["critic_iteration"] == saved["learner"]["critic_iteration"]
    finally:
        for process in (second, first, *controllers):
            if process is not None:
                process.stop()
        harness.close()


def test_a_checkpoint_of_another_algorithm_starts_fresh_with_a_warning_and_is_kept(tmp_path: Path) -> None:
    domain = domain_for(5)
    checkpoint = tmp_path / "mixer.json"
    harness = Harness(domain)
    controllers = [controller(f"c{i}", i, domain, tmp_path) for i in range(2)]
    exp3 = {"algorithm": "exp3", "controllers": "[c0,c1]", "checkpoint_path": str(checkpoint),
            "checkpoint_period": str(PERIOD)}
    first = mixer(domain, tmp_path, exp3, "exp3.log")
    second = None
    try:
        harness.wait_for(checkpoint.exists, 30.0, "the exp3 mixer's first checkpoint")
        first.stop()
        saved = checkpoint.read_bytes()
        started = time.monotonic()
        second = mixer(domain, tmp_path, {**exp3, **LEARNING}, "nac.log")
        harness.wait_for(lambda: any(t > started for t, _ in harness.learning), 20.0, "the nac mixer ticking")
        log = (tmp_path / "nac.log").read_text()
        assert "WARN" in log and "does not fit this mixer: checkpoint is for algorithm 'exp3'" in log, log
        assert "restored learning" not in log
        kept = tmp_path / "mixer.json.mismatch-0"
        assert kept.read_bytes() == saved, "the other algorithm's learning is kept, not overwritten"
        with harness.lock:
            fresh = next(values for t, values in harness.learning if t > started)
        assert [fresh["theta_c0"], fresh["theta_c1"]] == [1.0, 1.0], "a fresh start at theta_0"
    finally:
        for process in (second, first, *controllers):
            if process is not None:
                process.stop()
        harness.close()
