"""The cartpole table's two operating points: the paper's Delta and the harsh one.

K1 = K_opt + Delta and K2 = K_opt - Delta (policies/lqr.py perturb_gain).

- "paper": the paper's form, entries iid N(0, std^2) on the LQR gain
  ("absolute"), at the (std, seed) that the rule of delta_rule.py picks: walk
  STD_LADDER (the paper's 0.1 first), try seeds 0 .. SEEDS_PER_STD - 1 in
  order, and take the first seed whose K1 and K2 each fall in FALLS_BAND of the
  table's RULE_TRIALS evaluation starts (the paper: 38 and 46 of 100).
  PAPER_DELTA is that rule's answer, cached because the search simulates a few
  thousand gains; test_cartpole_delta_rule_picks_the_cached_seed reruns it and
  `improper-ros experiment cartpole --search-delta` reruns it for a table. Its
  std is above the paper's 0.1 because no seed below SEEDS_PER_STD qualifies at
  a smaller std on our pybullet cartpole: its gains are tens, so small absolute
  Deltas leave both gains stable (the search's counts per std are in its JSON).
- "harsh": the relative Delta_i = 0.7 |K_opt_i| N(0, 1), seed 11, that the
  table used first; both gains are unstable on the linearised model and fall in
  every trial. It stays as a second experiment (`--delta harsh`).

Each point also fixes the rollout length lt of the table's SPGE (SPGEConfig.fast
otherwise). Deviation from fast()'s lt = 200 at the paper point: its falls come
late in the 500-step episode, after a 201-step rollout has ended, so such
rollouts rate K1 best (their return never sees its falls); with lt = 499 a
rollout spans the whole evaluation episode. The harsh point keeps fast()'s 200,
where every fall comes early.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True)
class Delta:
    """One seeded perturbation: perturb_gain(K_opt, perturbation, scale, +/-1, seed)."""

    perturbation: str  # "absolute": Delta_i = scale N(0, 1); "relative": scale |K_i| N(0, 1)
    scale: float
    seed: int

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class OperatingPoint:
    """A table's Delta and its SPGE rollout length (lt; SPGEConfig.fast's other settings)."""

    name: str
    delta: Delta
    spge_rollout_length: int


PAPER_STD = 0.1
# the paper's std, then the 1-2-5 series up: the first rung with a qualifying seed wins
STD_LADDER = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0)
SEEDS_PER_STD = 500
FALLS_BAND = (25, 55)
RULE_TRIALS = 100

PAPER_DELTA = Delta("absolute", 5.0, 446)
HARSH_DELTA = Delta("relative", 0.7, 11)
OPERATING_POINTS = {
    "paper": OperatingPoint("paper", PAPER_DELTA, spge_rollout_length=499),
    "harsh": OperatingPoint("harsh", HARSH_DELTA, spge_rollout_length=200),
}
