"""A user's file, then a folder, put at checkpoint_path while the mixer runs: first the mixer is seen
saving there (the service and the periodic saves), then neither replaces what was put there; the
service says why, the log names the path, mixing and learning go on, and once the path is free again
the learned weights are saved.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from requirements import require

require("rclpy")
from mixer_dds_harness import Harness, controller, domain_for, mixer  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

pytestmark = pytest.mark.ros

PERIOD = 25  # ticks between periodic saves: half a second at 50 Hz
LEARNING = {"algorithm": "nac", "actor_batch": "10", "critic_batch": "5", "critic_iterations": "1",
            "checkpoint_period": str(PERIOD)}


def _save(harness: Harness) -> Trigger.Response:
    return harness._call(harness.save_client, Trigger.Request())


def _learned_steps(harness: Harness) -> float:
    with harness.lock:
        return harness.learning[-1][1]["steps"] if harness.learning else 0.0


def test_a_file_or_folder_put_at_the_path_is_never_saved_over(tmp_path: Path) -> None:
    domain = domain_for(13)
    checkpoint = tmp_path / "state" / "mixer.json"
    harness = Harness(domain)
    processes = [controller(f"c{i}", i, domain, tmp_path) for i in range(2)]
    mix = mixer(domain, tmp_path, {**LEARNING, "controllers": "[c0,c1]", "checkpoint_path": str(checkpoint)})
    processes.append(mix)
    try:
        harness.wait_for(lambda: _learned_steps(harness) > 2 * PERIOD, 30.0, "the mixer learning")
        # positive first: the mixer saves at the path, on request and every checkpoint_period ticks
        assert _save(harness).success and json.loads(checkpoint.read_text())["learner"]["steps"] > 0
        written = checkpoint.stat().st_mtime_ns
        harness.wait_for(lambda: checkpoint.stat().st_mtime_ns != written, 10.0, "a periodic save")

        checkpoint.unlink()
        checkpoint.write_text("my notes\n")
        reply = _save(harness)
        assert not reply.success and reply.message == (
            f"checkpoint {checkpoint} not saved: it is not a checkpoint the mixer wrote (not a JSON object)")
        steps = _learned_steps(harness)
        harness.wait_for(lambda: _learned_steps(harness) > steps + 3 * PERIOD, 20.0, "more learning, past 3 periods")
        assert checkpoint.read_text() == "my notes\n", "a user's file was saved over"
        assert sorted(p.name for p in checkpoint.parent.iterdir()) == ["mixer.json"]

        checkpoint.unlink()
        checkpoint.mkdir()
        reply = _save(harness)
        assert not reply.success and reply.message == f"checkpoint {checkpoint} not saved: it is a directory"
        assert checkpoint.is_dir() and not any(checkpoint.iterdir())
        harness.wait_for(lambda: f"checkpoint {checkpoint} not saved" in (tmp_path / "mixer.log").read_text(),
                         5.0, "the mixer's log naming the path")
        assert mix.alive()

        checkpoint.rmdir()
        steps = _learned_steps(harness)
        assert _save(harness).success
        assert json.loads(checkpoint.read_text())["learner"]["steps"] >= steps, "the learned weights were saved"
    finally:
        for process in reversed(processes):
            process.stop()
        harness.close()
