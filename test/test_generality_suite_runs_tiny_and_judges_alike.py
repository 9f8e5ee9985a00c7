"""The generality suite end to end at a tiny size (bench/generality.py's path, in this process): every policy of a
seed is judged on the same draws, the best fixed mixture is picked out of sample, a learner's start is shown."""

from __future__ import annotations

import sys

import pytest

from improper_ros.experiments.generality.learner_specs import DEFAULT, parse_spec
from improper_ros.experiments.generality.suite import run_suite
from improper_ros.experiments.generality.tasks import select_tasks
from improper_ros.experiments.trials.engine import Engine

SEEDS = 3


@pytest.fixture(scope="module")
def two_queue() -> dict:
    """Two queues at (0.4, 0.4), budgets and windows x 0.05 (1,000 learning slots; ~5 s here)."""
    learners = [parse_spec(DEFAULT), parse_spec("pinned=fixed:fixed_probabilities=[0.3, 0.7]")]
    with Engine(workers=0, progress=False) as engine:
        return run_suite(select_tasks(["two_queue"]), learners, SEEDS, engine, scale=0.05)["two_queue"]


def _fixed(task: dict, probabilities: list[float]) -> list[dict]:
    return next(e["results"] for e in task["fixed"] if e["probabilities"] == pytest.approx(probabilities))


def test_a_pinned_learner_is_judged_on_the_draws_of_the_same_fixed_mixture(two_queue: dict) -> None:
    """A learner that cannot move is, at start and end, exactly the grid's (0.3, 0.7) on every seed: same
    environment and controller draws per seed (common random numbers), so its score is that mixture's."""
    runs = two_queue["runs"]["pinned"]
    assert all(run["results"][0] == run["results"][-1] for run in runs)
    assert [run["results"][-1] for run in runs] == _fixed(two_queue, [0.3, 0.7])
    row = two_queue["summary"]["learners"]["pinned"]
    assert row["start"] == row["final"] < 1.0


def test_the_default_learner_starts_far_from_the_best_and_its_start_is_the_grid_point(two_queue: dict) -> None:
    """pi* = (0.5, 0.5) by the square-root rule: every out-of-sample pick is it, and the far start is 0.8 on the
    first policy (both candidates are 0.3 away; the first wins the tie)."""
    assert two_queue["summary"]["best_fixed_picks"] == [[0.5, 0.5]] * SEEDS
    assert two_queue["start"] == pytest.approx([0.8, 0.2])
    runs = two_queue["runs"]["default"]
    assert [run["results"][0] for run in runs] == _fixed(two_queue, [0.8, 0.2])
    assert [run["probabilities"][0] for run in runs] == [pytest.approx([0.8, 0.2])] * SEEDS
    row = two_queue["summary"]["learners"]["default"]
    assert row["steps"] == [0, 62, 125, 250, 500, 750, 1000]
    assert len(row["curve"]) == len(row["steps"])
    assert row["start"] == row["curve"][0] and row["final"] == row["curve"][-1]


def test_the_scale_runs_from_the_worse_base_to_the_best_fixed(two_queue: dict) -> None:
    summary = two_queue["summary"]
    worst = summary["base"][str(summary["worst_base"])]
    assert worst["score"] == pytest.approx(0.0)
    assert summary["best_fixed"]["score"] == pytest.approx(1.0)
    assert summary["uniform"]["score"] == pytest.approx(1.0)  # uniform is (0.5, 0.5), the pick


def test_the_suite_does_not_import_the_bench_extra(two_queue: dict) -> None:
    """PPO (stable-baselines3, torch) is the bench extra: a suite without --ppo never imports it."""
    assert "stable_baselines3" not in sys.modules and "torch" not in sys.modules
