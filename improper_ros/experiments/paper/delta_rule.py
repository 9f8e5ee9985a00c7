"""The rule that picks the paper's Delta for the cartpole table (cartpole_operating_points.py says why).

Walk STD_LADDER; at each std try seeds 0 .. SEEDS_PER_STD - 1 in order, draw
Delta_i = std N(0, 1) with default_rng(seed) (policies/lqr.py
absolute_perturbed_gain), and count the falls of K1 = K_opt + Delta and
K2 = K_opt - Delta, each held for all time, over the table's first
RULE_TRIALS evaluation starts with the table's episode cap. The first seed
whose two counts both lie in FALLS_BAND is the pick; its std is the first rung
where any seed does it.

Falls are counted on BatchedCartpole, the numpy copy of CartpoleEnv's physics
(test_paper_batched_cartpole: equal to ~1e-12 per step), because the search
simulates thousands of gains; the table then evaluates the pick on pybullet.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from tqdm import tqdm

from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv
from improper_ros.experiments.paper.batched import BatchedCartpole
from improper_ros.experiments.paper.cartpole_operating_points import (
    FALLS_BAND,
    RULE_TRIALS,
    SEEDS_PER_STD,
    STD_LADDER,
    Delta,
)
from improper_ros.experiments.paper.cartpole_table import EVALUATION_SEED_BASE, design_gains


def evaluation_starts(trials: int, initial_range: float) -> np.ndarray:
    """trials x 4: trial t starts where CartpoleEnv.reset(seed=EVALUATION_SEED_BASE + t) puts it."""
    return np.stack([
        np.random.default_rng(EVALUATION_SEED_BASE + t).uniform(-initial_range, initial_range, size=4)
        for t in range(trials)
    ])


def fixed_gain_falls(
    sim: BatchedCartpole, gains: np.ndarray, starts: np.ndarray, max_steps: int
) -> tuple[np.ndarray, np.ndarray]:
    """(falls, mean steps upright) of each of G gains (G x 4), each held from every start.

    Steps upright count the falling step, as evaluate_mixture's env.steps does.
    """
    trials = len(starts)
    states = np.tile(starts, (len(gains), 1))
    per_row = np.repeat(np.asarray(gains, dtype=float), trials, axis=0)
    alive = np.ones(len(states), dtype=bool)
    steps = np.zeros(len(states), dtype=np.int64)
    for _ in range(max_steps):
        if not alive.any():
            break
        forces = -np.einsum("ni,ni->n", per_row, states)
        nxt, _, fell = sim.step(states, forces)
        states = np.where(alive[:, None], nxt, states)  # a fallen cart stays where it fell
        steps += alive
        alive &= ~fell
    falls = (~alive).reshape(len(gains), trials).sum(axis=1)
    return falls, steps.reshape(len(gains), trials).mean(axis=1)


@dataclass
class DeltaSearch:
    """The rule's answer and the numbers it saw on every rung it tried."""

    pick: Delta | None
    falls: dict[str, Any] = field(default_factory=dict)  # K1/K2 falls and mean steps at the pick
    rungs: list[dict[str, Any]] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"pick": None if self.pick is None else self.pick.as_dict(), "falls": self.falls,
                "rungs": self.rungs, "rule": {"std_ladder": list(STD_LADDER), "seeds_per_std": SEEDS_PER_STD,
                                              "falls_band": list(FALLS_BAND), "trials": RULE_TRIALS}}


def find_paper_delta(
    env: CartpoleEnv,
    ladder: tuple[float, ...] = STD_LADDER,
    seeds: int = SEEDS_PER_STD,
    band: tuple[int, int] = FALLS_BAND,
    trials: int = RULE_TRIALS,
    chunk: int = 50,
    progress: bool = False,
) -> DeltaSearch:
    """The first (std, seed) of the rule on env's cartpole (see the module docstring).

    Seeds are scanned in chunks in order; K2 is simulated only for the seeds
    whose K1 already lies in the band, which changes the cost, not the answer.
    """
    sim = BatchedCartpole(env)
    optimal = design_gains(env, Delta("absolute", 0.0, 0))["K_opt"]
    starts = evaluation_starts(trials, env.config.initial_range)
    max_steps = env.config.max_steps
    low, high = band
    search = DeltaSearch(pick=None)
    bar = tqdm(total=len(ladder) * seeds, desc="delta rule", unit="seed", disable=not progress, leave=False)
    for std in ladder:
        rung: dict[str, Any] = {"std": std, "seeds_tried": 0, "k1_in_band": 0, "pick": None}
        search.rungs.append(rung)
        for first in range(0, seeds, chunk):
            seed_range = np.arange(first, min(first + chunk, seeds))
            deltas = np.stack([std * np.random.default_rng(int(s)).standard_normal(4) for s in seed_range])
            k1_falls, k1_steps = fixed_gain_falls(sim, optimal + deltas, starts, max_steps)
            candidates = np.flatnonzero((k1_falls >= low) & (k1_falls <= high))
            k2_falls, k2_steps = fixed_gain_falls(sim, optimal - deltas[candidates], starts, max_steps)
            both = candidates[(k2_falls >= low) & (k2_falls <= high)]
            if len(both):
                index = int(both[0])
                at = int(np.flatnonzero(candidates == index)[0])
                rung["seeds_tried"] += index + 1
                rung["k1_in_band"] += at + 1
                rung["pick"] = int(seed_range[index])
                search.pick = Delta("absolute", std, int(seed_range[index]))
                search.falls = {"K1": int(k1_falls[index]), "K2": int(k2_falls[at]),
                                "K1_mean_steps": float(k1_steps[index]), "K2_mean_steps": float(k2_steps[at])}
                bar.close()
                return search
            rung["seeds_tried"] += len(seed_range)
            rung["k1_in_band"] += len(candidates)
            bar.update(len(seed_range))
    bar.close()
    return search


def search_delta(urdf: str = "gym", max_steps: int = 500, progress: bool = False) -> dict[str, Any]:
    """The rule's search on a cartpole of this URDF and episode cap, as JSON data."""
    with CartpoleEnv(CartpoleConfig(urdf=urdf, max_steps=max_steps)) as env:
        return find_paper_delta(env, progress=progress).as_dict()
