"""One WARN when learning has saturated the mixture: a controller's pi below SATURATED.

Variant paper takes every reward as it comes (Alg. 2-3 exactly), so one outlier fixes its mixture
for good: a reward of -1e12 moves theta by millions, and a controller whose pi underflows is never
sampled again, so nothing brings it back (test/test_mixer_warns_once_when_the_mixture_saturates.py).
The mixer cannot tell an outlier from a real cost, so it says what happened, once, with the remedy
(reward_limits, or variant robust, whose standardised TD errors and trust region bound each step);
it does not change what the paper's learner does.
"""

from __future__ import annotations

from improper_ros.core.mixer_core import MixerCore

SATURATED = 1e-9
# a fixed mixture is configured, not learned: a tiny pi there is the user's choice; halving plays the grid's
# mixtures, zeros included, and ends on one of them by design
UNLEARNED_ALGORITHMS = ("fixed", "halving")


class SaturationWatch:
    """check() returns the warning the first time some controller's pi is below SATURATED while learning."""

    def __init__(self) -> None:
        self.warned = False

    def check(self, core: MixerCore, algorithm: str) -> str | None:
        learner = core.learner
        if self.warned or learner is None or not core.learning_enabled or algorithm in UNLEARNED_ALGORITHMS:
            return None
        probabilities = learner.probabilities()
        low = [name for name, p in zip(core.controllers, probabilities, strict=True) if p < SATURATED]
        if not low:
            return None
        self.warned = True
        theta = ", ".join(f"{t:.3g}" for t in learner.theta)
        return (f"mixture saturated: pi({', '.join(low)}) < {SATURATED:g} (theta = [{theta}]); such a controller "
                "is never sampled again. One outlier reward does this to variant paper: set reward_limits "
                "(the shipped configs do), or use variant robust")
