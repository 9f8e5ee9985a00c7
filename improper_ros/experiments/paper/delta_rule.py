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

import dataclasses
import functools
from collections.abc import Iterable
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

CHUNK = 50  # seeds per scan: one batch of the dynamics, and one trial-engine task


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


@dataclass
class ChunkScan:
    """One chunk of a rung's seeds: K1's falls and mean steps for each seed, K2's for the seeds whose K1 lies
    in the band (the candidates, as indices into the chunk)."""

    std: float
    seeds: list[int]
    k1_falls: list[int]
    k1_steps: list[float]
    candidates: list[int]
    k2_falls: list[int]
    k2_steps: list[float]

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def scan_chunk(sim: BatchedCartpole, optimal: np.ndarray, starts: np.ndarray, max_steps: int, std: float,
               seeds: np.ndarray, band: tuple[int, int] = FALLS_BAND) -> ChunkScan:
    """Delta_i = std N(0, 1) from default_rng(seed) for each seed; K1 = K_opt + Delta everywhere, K2 = K_opt -
    Delta only where K1 falls within the band (which changes the cost, not the answer)."""
    low, high = band
    deltas = np.stack([std * np.random.default_rng(int(s)).standard_normal(4) for s in seeds])
    k1_falls, k1_steps = fixed_gain_falls(sim, optimal + deltas, starts, max_steps)
    candidates = np.flatnonzero((k1_falls >= low) & (k1_falls <= high))
    k2_falls, k2_steps = fixed_gain_falls(sim, optimal - deltas[candidates], starts, max_steps)
    return ChunkScan(float(std), [int(s) for s in seeds], k1_falls.tolist(), k1_steps.tolist(),
                     candidates.tolist(), k2_falls.tolist(), k2_steps.tolist())


def chunk_seeds(seeds: int, chunk: int) -> list[np.ndarray]:
    """Seeds 0 .. seeds - 1 of a rung, in chunks, in order."""
    return [np.arange(first, min(first + chunk, seeds)) for first in range(0, seeds, chunk)]


def pick_from(scans: Iterable[ChunkScan], band: tuple[int, int] = FALLS_BAND, progress: bool = False) -> DeltaSearch:
    """The rule's answer from the chunks' scans in ladder order (rung by rung, each rung's chunks in seed
    order): the first seed whose K1 and K2 both fall within the band. Scans after the pick are not read."""
    low, high = band
    search = DeltaSearch(pick=None)
    rung: dict[str, Any] = {}
    bar = tqdm(desc="delta rule", unit="seed", disable=not progress, leave=False)
    for scan in scans:
        if not rung or rung["std"] != scan.std:
            rung = {"std": scan.std, "seeds_tried": 0, "k1_in_band": 0, "pick": None}
            search.rungs.append(rung)
        k2_falls = np.asarray(scan.k2_falls, dtype=np.int64)
        both = np.asarray(scan.candidates, dtype=np.int64)[(k2_falls >= low) & (k2_falls <= high)]
        if len(both):
            index = int(both[0])
            at = scan.candidates.index(index)
            rung["seeds_tried"] += index + 1
            rung["k1_in_band"] += at + 1
            rung["pick"] = scan.seeds[index]
            search.pick = Delta("absolute", scan.std, scan.seeds[index])
            search.falls = {"K1": scan.k1_falls[index], "K2": scan.k2_falls[at],
                            "K1_mean_steps": scan.k1_steps[index], "K2_mean_steps": scan.k2_steps[at]}
            break
        rung["seeds_tried"] += len(scan.seeds)
        rung["k1_in_band"] += len(scan.candidates)
        bar.update(len(scan.seeds))
    bar.close()
    return search


def rule_setting(env: CartpoleEnv, trials: int = RULE_TRIALS) -> tuple[BatchedCartpole, np.ndarray, np.ndarray]:
    """The batched dynamics, K_opt and the table's first `trials` evaluation starts, on env's cartpole."""
    optimal = design_gains(env, Delta("absolute", 0.0, 0))["K_opt"]
    return BatchedCartpole(env), optimal, evaluation_starts(trials, env.config.initial_range)


def find_paper_delta(
    env: CartpoleEnv,
    ladder: tuple[float, ...] = STD_LADDER,
    seeds: int = SEEDS_PER_STD,
    band: tuple[int, int] = FALLS_BAND,
    trials: int = RULE_TRIALS,
    chunk: int = CHUNK,
    progress: bool = False,
) -> DeltaSearch:
    """The first (std, seed) of the rule on env's cartpole (see the module docstring), scanning the chunks
    in order and stopping at the pick."""
    sim, optimal, starts = rule_setting(env, trials)
    scans = (scan_chunk(sim, optimal, starts, env.config.max_steps, std, chunk_of, band)
             for std in ladder for chunk_of in chunk_seeds(seeds, chunk))
    return pick_from(scans, band, progress)


def search_delta(urdf: str = "gym", max_steps: int = 500, progress: bool = False) -> dict[str, Any]:
    """The rule's search on a cartpole of this URDF and episode cap, as JSON data."""
    with CartpoleEnv(CartpoleConfig(urdf=urdf, max_steps=max_steps)) as env:
        return find_paper_delta(env, progress=progress).as_dict()


# The search as trial-engine tasks: every chunk of the whole ladder is scanned, the pick read from them in
# order. Rungs after the pick's are scanned for nothing (at the paper point, std 10 and 20: seeds that
# fall within a few steps, cheap), the price of scanning all rungs at once.

def search_chunks(ladder: tuple[float, ...] = STD_LADDER, seeds: int = SEEDS_PER_STD,
                  chunk: int = CHUNK) -> list[tuple[float, int, int]]:
    """(std, first seed, seeds) of every chunk of the ladder, in ladder order."""
    return [(std, int(part[0]), len(part)) for std in ladder for part in chunk_seeds(seeds, chunk)]


@functools.lru_cache(maxsize=2)
def _rule_setting(urdf: str, max_steps: int) -> tuple[BatchedCartpole, np.ndarray, np.ndarray]:
    with CartpoleEnv(CartpoleConfig(urdf=urdf, max_steps=max_steps)) as env:
        return rule_setting(env)


def scan_task(std: float, first: int, count: int, urdf: str = "gym", max_steps: int = 500) -> dict[str, Any]:
    """scan_chunk of seeds first .. first + count - 1 at `std` (a worker builds the dynamics once)."""
    sim, optimal, starts = _rule_setting(urdf, max_steps)
    return scan_chunk(sim, optimal, starts, max_steps, std, np.arange(first, first + count)).as_dict()


def search_from(scans: list[dict[str, Any]]) -> dict[str, Any]:
    """search_delta's answer from scan_task's outcomes in search_chunks' order."""
    return pick_from(ChunkScan(**scan) for scan in scans).as_dict()
