"""Why spge_path4 needs common random numbers, measured: MER against MaxWeight in paired rollouts.

SPGE on the path graph has to see that MER beats MaxWeight by a few percent of delay. Each pair
below rolls out pure MER and pure MaxWeight for one rollout of the tuned SPGE (length, discount)
from empty queues on the same arrivals and the same controller draws (same seeds), exactly what
the default variant's common random numbers give an antithetic pair. Reported: the mean paired
difference of the discounted returns (MER - MW) with its standard error, the std of the paired
differences, and the std the same difference has when the two rollouts are drawn independently
(MER of pair i against MW of pair i + 1). The second comparison is the mixture pi(MER) = p_low
(the rest on MaxWeight) against MaxWeight alone, paired the same way: how flat the return is near
the MaxWeight corner, where a trial that starts there gets little gradient towards MER.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from improper_ros.core.baselines import FixedMixture
from improper_ros.core.rollout import UniformStream, run_rollout
from improper_ros.envs.controlled import QueueEnv
from improper_ros.envs.queues import NETWORKS, QueueNetworkConfig
from improper_ros.experiments.paper.cases import PaperCase

SEED_BASE = 50_000  # apart from every trial's seeds


def returns(case: PaperCase, p_mer: float, first: int, pairs: int, length: int, discount: float,
            seed: int) -> list[float]:
    """The discounted returns of pairs first .. first + pairs - 1 under pi(MER) = p_mer (the rest MaxWeight)."""
    network = QueueNetworkConfig(rates=case.rates, schedules=NETWORKS[case.network], buffer=case.buffer)
    weights = discount ** np.arange(length)
    out = []
    for pair in range(first, first + pairs):
        pair_seed = SEED_BASE + seed * 10_007 + pair
        env = QueueEnv(network, ("max_weight", "mer"), pair_seed, case.tie_break)
        rollout = run_rollout(env, FixedMixture([1.0 - p_mer, p_mer], 2), UniformStream(pair_seed + 7), steps=length,
                              record_every=length)
        out.append(float(-rollout.costs @ weights))
    return out


def compare(values: np.ndarray, reference: np.ndarray) -> dict[str, float]:
    """Paired statistics of values - reference, and the std of the difference unpaired (shifted by one)."""
    paired = values - reference
    unpaired = values - np.roll(reference, 1)
    return {"mean": float(paired.mean()), "stderr": float(paired.std(ddof=1) / np.sqrt(len(paired))),
            "paired_std": float(paired.std(ddof=1)), "unpaired_std": float(unpaired.std(ddof=1))}


def rollout_settings(case: PaperCase) -> tuple[int, float]:
    """(length, discount) of the tuned SPGE's rollouts on the case."""
    spge = case.extra.get("spge", {})
    return int(spge.get("rollout_length", 500)), float(spge.get("discount", 0.998))


def mixtures(p_low: float = 0.1) -> dict[str, float]:
    """pi(MER) of each rollout policy: MaxWeight alone, MER alone, and p_low of MER."""
    return {"max_weight": 0.0, "mer": 1.0, "low_mer": p_low}


def analysis_from(pairs: int, length: int, discount: float, p_low: float,
                  found: dict[str, list[float]]) -> dict[str, Any]:
    """mer_vs_max_weight's result from each policy's returns."""
    max_weight = np.asarray(found["max_weight"])
    return {"pairs": pairs, "rollout_length": length, "discount": discount, "p_low": p_low,
            "mer": compare(np.asarray(found["mer"]), max_weight),
            "low_mer": compare(np.asarray(found["low_mer"]), max_weight)}


def mer_vs_max_weight(case: PaperCase, pairs: int, seed: int = 0, p_low: float = 0.1) -> dict[str, Any]:
    length, discount = rollout_settings(case)
    found = {name: returns(case, p, 0, pairs, length, discount, seed) for name, p in mixtures(p_low).items()}
    return analysis_from(pairs, length, discount, p_low, found)
