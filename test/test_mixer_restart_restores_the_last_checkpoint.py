"""kill -9 the learning mixer and start it again: theta and the critic weights are those of the
last checkpoint, and at most checkpoint_period ticks of learning were lost.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")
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
