"""Common random numbers for spge_path4: a -u rollout replays the +u rollout's arrivals and uniforms."""

from __future__ import annotations

import dataclasses

import numpy as np

from improper_ros.core.spge import SPGE
from improper_ros.experiments.paper import runner as paper_runner
from improper_ros.experiments.paper.cases import CASES
from improper_ros.experiments.paper.envs import make_env

PATH4 = next(c for c in CASES if c.name == "spge_path4")


def test_restore_replays_the_arrival_stream() -> None:
    env = make_env(PATH4, 10_000, seed=3)
    env.reset()
    for _ in range(4090):  # cross a 4096-slot arrival block inside the replayed stretch
        env.step(0)
    snap = env.snapshot()
    env.reset()
    first = [env.step(1)[1] for _ in range(20)]
    env.restore(snap)
    env.reset()
    assert [env.step(1)[1] for _ in range(20)] == first


def test_antithetic_pair_sees_identical_rollouts_when_directions_vanish(monkeypatch) -> None:
    """With alpha -> 0 both mixtures of a pair are equal, so CRN must make their returns equal exactly."""
    case = dataclasses.replace(PATH4, extra={**PATH4.extra, "spge": {**PATH4.extra["spge"], "perturbation": 1e-12,
                                                                     "rollout_length": 50}})
    pairs: list[float] = []
    original = SPGE._update

    def spy(self: SPGE) -> None:
        pairs.extend(self.state.run_means)  # (mr(+u) - mr(-u)) / 2 of every direction of this update
        original(self)

    monkeypatch.setattr(SPGE, "_update", spy)
    paper_runner.run_trial(case, "spge", "default", 51 * 4 * 2 * 2 * 2, seed=0)
    assert len(pairs) == 4 and np.allclose(pairs, 0.0, atol=1e-6)
    # without CRN the same pairs differ by the arrival noise
    pairs.clear()
    paper_runner.run_trial(dataclasses.replace(case, extra={**case.extra, "crn": False}), "spge", "default",
                           51 * 4 * 2 * 2 * 2, seed=0)
    assert len(pairs) == 4 and np.abs(pairs).max() > 1.0
