"""The rule that picks two base policies for a gymnasium classic-control task, from a family of simple controllers.

Family: bang-bang on one velocity of the observation, "the high action when observation[index] > c,
else the low action", c on a ladder (MountainCarContinuous: force +1 or -1 on the car's velocity;
Acrobot: torque +1 or -1 on the second joint's angular velocity). On MountainCar-v0 every threshold
pair mixes no better than its members alone (the rule's step 4 finds none), so there c is the
slope of the switching line through the valley's bottom: push right when v > c (x + 0.52).

Rule (deterministic; as the robot's follower rule brackets the best lookahead):

1. each member of the ladder alone runs RULE_EPISODES whole episodes from reset(seed=RULE_SEED);
   its value is the mean return;
2. `best` is the member with the highest value;
3. the candidates on each side of `best` are the members whose value is below best's by at least
   GAP x (best - worst value on the ladder), nearest first: low (c below best's) and high (c above);
4. pairs (low, high) are tried nearest first (by the sum of their ranks, then the low rank); the
   first pair of which one of the mixtures MIXTURES (weight on low) beats both alone by at least
   MARGIN x the spread, over the same episodes (controller drawn per step from a generator seeded
   RULE_SEED), is picked.

The best member itself is left out, so neither pick is the best controller of the family; drawn at
random per step, low and high act as a threshold between theirs, which is what lets an interior
mixture beat both; step 4 makes sure one does on the rule's episodes. The suite's grid measures it
again on its own seeds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

RULE_EPISODES = 20
RULE_SEED = 12_345  # apart from the suite's seeds (0.. for learning, 1000.. for judging)
GAP = 0.25
MIXTURES = (0.25, 0.5, 0.75)
MARGIN = 0.05  # of the ladder's spread: how much better than both alone a mixture must be


@dataclass(frozen=True)
class ThresholdFamily:
    """high if observation[index] > c (or, with `slope_of` set, > c * (observation[slope_of] - offset)), else low."""

    env_id: str
    index: int
    high: Any
    low: Any
    ladder: tuple[float, ...]
    slope_of: int | None = None
    offset: float = 0.0

    def policy(self, c: float) -> Any:
        index, slope_of, offset = self.index, self.slope_of, self.offset
        if isinstance(self.high, int):
            high, low = self.high, self.low
        else:
            high, low = np.array([self.high], dtype=np.float32), np.array([self.low], dtype=np.float32)
        if slope_of is None:
            return lambda observation: high if observation[index] > c else low
        return lambda observation: high if observation[index] > c * (observation[slope_of] - offset) else low

    def as_dict(self) -> dict[str, Any]:
        return {"env_id": self.env_id, "index": self.index, "high": self.high, "low": self.low,
                "ladder": list(self.ladder), "slope_of": self.slope_of, "offset": self.offset}


def _ladder(low: float, high: float, step: float) -> tuple[float, ...]:
    return tuple(round(float(x), 6) for x in np.arange(low, high + step / 2, step))


FAMILIES = {
    # push right when the velocity is above a line through the valley's bottom (x = -0.52) of slope c
    "MountainCar-v0": ThresholdFamily("MountainCar-v0", 1, 2, 0, _ladder(-0.2, 0.2, 0.025), slope_of=0,
                                      offset=-0.52),
    "MountainCarContinuous-v0": ThresholdFamily("MountainCarContinuous-v0", 1, 1.0, -1.0,
                                                _ladder(-0.02, 0.02, 0.005)),
    "Acrobot-v1": ThresholdFamily("Acrobot-v1", 5, 2, 0, _ladder(-1.0, 1.0, 0.25)),
}


def mean_return(env_id: str, policies: Sequence[Any], weights: Sequence[float], episodes: int = RULE_EPISODES,
                seed: int = RULE_SEED) -> float:
    """Mean return of `episodes` episodes from reset(seed=seed), drawing a policy per step with `weights`."""
    env = gymnasium.make(env_id)
    draws = np.random.default_rng(seed)
    cumulative = np.cumsum(weights)
    try:
        observation, _ = env.reset(seed=seed)
        returns = []
        for _ in range(episodes):
            total, done = 0.0, False
            while not done:
                policy = policies[min(int(np.searchsorted(cumulative, draws.random(), side="right")),
                                      len(policies) - 1)]
                observation, reward, terminated, truncated, _ = env.step(policy(observation))
                total += float(reward)
                done = terminated or truncated
            returns.append(total)
            observation, _ = env.reset()
        return float(np.mean(returns))
    finally:
        env.close()


def candidates(values: Sequence[float], gap: float = GAP) -> tuple[list[int], list[int]]:
    """Indices below the cut on each side of the best member, nearest first; ValueError if a side has none."""
    best = int(np.argmax(values))
    cut = values[best] - gap * (values[best] - min(values))
    low = [i for i in range(best - 1, -1, -1) if values[i] <= cut]
    high = [i for i in range(best + 1, len(values)) if values[i] <= cut]
    if not low or not high or cut >= values[best]:
        raise ValueError(f"no member {gap:g} of the spread below the best (index {best}) on both sides")
    return low, high


def pick_thresholds(env_id: str) -> dict[str, Any]:
    """The rule's two thresholds for `env_id` and every value it read."""
    family = FAMILIES[env_id]
    alone = [mean_return(env_id, [family.policy(c)], [1.0]) for c in family.ladder]
    low, high = candidates(alone)
    tried = []
    for i, j in sorted(((i, j) for i in range(len(low)) for j in range(len(high))), key=lambda ij: (sum(ij), ij[0])):
        pair = [family.policy(family.ladder[low[i]]), family.policy(family.ladder[high[j]])]
        mixed = {w: mean_return(env_id, pair, [w, 1.0 - w]) for w in MIXTURES}
        tried.append({"thresholds": [family.ladder[low[i]], family.ladder[high[j]]], "mixtures": mixed})
        if max(mixed.values()) >= max(alone[low[i]], alone[high[j]]) + MARGIN * (max(alone) - min(alone)):
            return {"family": family.as_dict(), "values": alone, "best": family.ladder[int(np.argmax(alone))],
                    "thresholds": tried[-1]["thresholds"], "tried": tried, "gap": GAP, "margin": MARGIN,
                    "episodes": RULE_EPISODES, "seed": RULE_SEED}
    raise ValueError(f"{env_id}: no pair of the rule's candidates has a mixture {MARGIN:g} of the spread better "
                     "than both alone")
