"""The rule of delta_rule.py picks cartpole_operating_points.PAPER_DELTA, and its batched falls are pybullet's.

Measured (find_paper_delta on the gym URDF, 500-step cap): no seed of 0..499 qualifies at std 0.1,
0.2, 0.5, 1 (K1 in the band for 0 seeds each) or 2 (K1 in the band for 3 seeds, never K2 as well);
at std 5 seed 446 is the first, K1 26 and K2 40 falls of 100 (mean steps 487.03 and 475.79), the
same on pybullet. The full search takes ~20-35 s here.
"""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv
from improper_ros.experiments.paper.batched import BatchedCartpole
from improper_ros.experiments.paper.cartpole_operating_points import FALLS_BAND, PAPER_DELTA, PAPER_STD
from improper_ros.experiments.paper.cartpole_table import EVALUATION_SEED_BASE, design_gains, evaluate_mixture
from improper_ros.experiments.paper.delta_rule import (
    evaluation_starts,
    find_paper_delta,
    fixed_gain_falls,
    scan_task,
    search_chunks,
    search_from,
)
from improper_ros.experiments.trials.cache import normalise


@pytest.fixture(scope="module")
def env():
    with CartpoleEnv(CartpoleConfig()) as cartpole:
        yield cartpole


@pytest.mark.slow
def test_rule_picks_the_cached_paper_delta_and_pybullet_agrees(env) -> None:
    search = find_paper_delta(env)
    print(search.as_dict())
    assert search.pick == PAPER_DELTA
    assert search.rungs[0]["std"] == PAPER_STD and search.rungs[0]["pick"] is None
    assert all(rung["pick"] is None and rung["seeds_tried"] == 500 for rung in search.rungs[:-1])
    low, high = FALLS_BAND
    assert low <= search.falls["K1"] <= high and low <= search.falls["K2"] <= high
    gains = design_gains(env, PAPER_DELTA)
    for name in ("K1", "K2"):
        pybullet = evaluate_mixture(env, [gains[name]], np.ones(1), 100, progress=False)
        assert pybullet["falls"] == search.falls[name]
        assert pybullet["mean_steps"] == pytest.approx(search.falls[f"{name}_mean_steps"])


def test_evaluation_starts_are_the_tables(env) -> None:
    starts = evaluation_starts(5, env.config.initial_range)
    for trial, start in enumerate(starts):
        np.testing.assert_array_equal(start, env.reset(seed=EVALUATION_SEED_BASE + trial))


def test_batched_falls_equal_pybullets_on_falling_and_stable_gains(env) -> None:
    gains = design_gains(env, PAPER_DELTA)
    chosen = np.stack([gains["K1"], gains["K_opt"]])
    falls, mean_steps = fixed_gain_falls(BatchedCartpole(env), chosen, evaluation_starts(12, 0.05), 500)
    for gain, fell, steps in zip(chosen, falls, mean_steps, strict=True):
        pybullet = evaluate_mixture(env, [gain], np.ones(1), 12, progress=False)
        assert (pybullet["falls"], pybullet["mean_steps"]) == (fell, pytest.approx(steps))
    assert falls[0] > 0 and falls[1] == 0  # the check compares a falling gain, not only stable ones


def test_rule_reports_no_pick_when_no_seed_qualifies(env) -> None:
    search = find_paper_delta(env, ladder=(PAPER_STD,), seeds=20, chunk=10)
    assert search.pick is None
    assert search.rungs == [{"std": PAPER_STD, "seeds_tried": 20, "k1_in_band": 0, "pick": None}]
    assert search.as_dict()["pick"] is None


def test_the_search_in_chunks_as_the_trial_engine_runs_it_is_the_sequential_search(env) -> None:
    """Two rungs: std 2 (K1 in the band for a few seeds, never K2 as well) and std 5 up to its pick, seed 446."""
    ladder, seeds = (2.0, PAPER_DELTA.scale), 450
    sequential = find_paper_delta(env, ladder=ladder, seeds=seeds).as_dict()
    chunks = search_chunks(ladder, seeds)
    assert len(chunks) == 2 * 9 and chunks[9] == (PAPER_DELTA.scale, 0, 50)
    scans = [normalise(scan_task(std, first, count)) for std, first, count in chunks]  # through JSON, as cached
    assert search_from(scans) == sequential
    assert sequential["pick"] == PAPER_DELTA.as_dict() and sequential["rungs"][0]["k1_in_band"] > 0
