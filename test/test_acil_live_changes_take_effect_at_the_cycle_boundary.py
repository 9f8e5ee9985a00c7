"""Lowering B, H or T_c mid-cycle never stalls learning: the new sizes start at the next cycle.

The bug this guards against: exact `==` batch triggers with the configuration swapped mid-batch
(pending rows already past the new size) made 0 actor updates in 5,000 steps while the pending
rows grew without bound. Here each change lands mid-cycle; actor updates must go on within two
cycles (the old one finishing, one new one) and pending transitions never exceed one cycle.
"""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.core.acil_variants import build_acil, reconfigure


def _transitions(seed: int):
    rng = np.random.default_rng(seed)
    while True:
        yield (rng.integers(0, 30, 2).astype(float), int(rng.integers(2)), -float(rng.integers(0, 40)),
               rng.integers(0, 30, 2).astype(float))


def _cycle(settings: dict, learner) -> int:
    config = learner.config
    return config.critic_batch * config.critic_iterations + config.actor_batch


@pytest.mark.parametrize("variant", ["robust", "paper"])
@pytest.mark.parametrize("change", [{"critic_batch": 5}, {"actor_batch": 7}, {"critic_iterations": 1},
                                    {"critic_batch": 3, "actor_batch": 4, "critic_iterations": 1}])
def test_lowered_batches_keep_the_actor_updating(variant: str, change: dict) -> None:
    settings = {"variant": variant}
    learner = build_acil("nac", 2, 2, settings)
    old_cycle = _cycle(settings, learner)
    stream = _transitions(1)
    for _ in range(old_cycle + old_cycle // 2 + 3):  # mid-way through the second cycle
        learner.observe(*next(stream))
    reconfigure(learner, "nac", {**settings, **change})
    assert learner.config.actor_batch == build_acil("nac", 2, 2, settings).config.actor_batch  # not yet
    updates = learner.actor_updates
    steps, new_cycle = 0, None
    while learner.actor_updates < updates + 2:
        learner.observe(*next(stream))
        steps += 1
        new_cycle = _cycle(settings, learner)
        assert learner.pending_transitions() <= max(old_cycle, new_cycle)
        assert steps <= old_cycle + new_cycle, f"no two actor updates within two cycles of {change}"
    assert all(getattr(learner.config, k) == v for k, v in change.items())  # in force after the boundary
    for _ in range(20 * new_cycle):  # and it keeps going at the new size
        learner.observe(*next(stream))
        assert learner.pending_transitions() <= new_cycle
    assert learner.actor_updates >= updates + 2 + 19


def test_switching_ac_and_nac_keeps_the_critic() -> None:
    learner = build_acil("nac", 2, 2, {})
    stream = _transitions(2)
    for _ in range(250):
        learner.observe(*next(stream))
    critic = learner.critic_weights()
    reconfigure(learner, "ac", {})
    np.testing.assert_array_equal(learner.critic_weights(), critic)
    for _ in range(200):
        learner.observe(*next(stream))
    assert learner.config.algorithm == "ac" and np.any(learner.critic_weights() != critic)


def test_shape_changes_are_refused_while_learning() -> None:
    learner = build_acil("nac", 2, 2, {})
    with pytest.raises(ValueError, match="features"):
        reconfigure(learner, "nac", {"robust_addons": ["nlms", "td_standardise", "whole_cycle", "kesten",
                                                      "trust_region"]})
    with pytest.raises(ValueError, match="robust_addons cannot change"):
        reconfigure(learner, "nac", {"robust_addons": ["nlms", "quadratic"]})
