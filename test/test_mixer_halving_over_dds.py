"""The mixer runs the halving learner (core/halving.py) through ROS: its race over DDS ends on the mixture
that earns the most, it then forwards only that mixture's controller, and a kill -9 and restart resumes from
the checkpoint with the race decided.

Controllers c0, c1, c2 always send 0, 1, 2; the harness rewards each state with -|last command - 1|, so the
one-hot (0, 1, 0) earns 0 a tick and every other mixture of the 0.5 grid at most -0.5 on average. Blocks
of 10 ticks (0.2 s at 50 Hz), 2 not scored: 6 mixtures x 1 block, then the best 2 x 2 blocks, 100 ticks in
all. Measured: decided within about 3 s of the first tick, on (0, 1, 0)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from requirements import require

require("rclpy")
from mixer_dds_harness import Harness, controller, domain_for, mixer  # noqa: E402

pytestmark = pytest.mark.ros

HALVING = {"algorithm": "halving", "halving_grid_step": "0.5", "halving_block": "10", "halving_settle": "2",
           "halving_blocks": "1", "controllers": "[c0,c1,c2]", "checkpoint_period": "20"}


def test_the_race_ends_on_the_best_mixture_and_survives_a_restart(tmp_path: Path) -> None:
    domain = domain_for(11)
    checkpoint = tmp_path / "mixer.json"
    harness = Harness(domain)
    harness.reward_of = lambda last: -6.0 if last is None else -abs(last - 1)
    controllers = [controller(f"c{i}", i, domain, tmp_path) for i in range(3)]
    parameters = {**HALVING, "checkpoint_path": str(checkpoint)}
    first = mixer(domain, tmp_path, parameters, "mixer-1.log")
    second = None
    try:
        # the race forwards every controller first: its blocks hold mixtures of all three
        harness.wait_for_values({0, 1, 2}, 0.0, timeout=30.0)

        def decided() -> bool:  # the checkpoint (every 20 ticks) says who won
            try:
                return json.loads(checkpoint.read_text())["learner"]["winner"] >= 0
            except (OSError, ValueError, KeyError):
                return False

        harness.wait_for(decided, 30.0, "a checkpoint of the decided race")
        settled = time.monotonic() + 0.5
        time.sleep(1.5)
        assert harness.values_between(settled) == {1}, "after the race only c1 is forwarded"
        with harness.lock:
            sampled = [p for t, p, _ in harness.probabilities if t > settled]
            answer = [harness.learning[-1][1][f"theta_c{i}"] for i in range(3)]
        assert sampled and all(p == pytest.approx([0.0, 1.0, 0.0]) for p in sampled)
        assert answer == pytest.approx([-30.0, 0.0, -30.0])  # theta = log pi of the answer, floored
        first.kill()
        saved = json.loads(checkpoint.read_text())["learner"]
        assert saved["arms"][saved["winner"]] == [0.0, 1.0, 0.0]

        restarted = time.monotonic()
        second = mixer(domain, tmp_path, parameters, "mixer-2.log")
        harness.wait_for_values({1}, restarted, timeout=20.0)
        time.sleep(1.5)
        assert harness.values_between(restarted) == {1}, "the restarted mixer resumes the decided race"
    finally:
        for process in (second, first, *controllers):
            if process is not None:
                process.stop()
        harness.close()
