"""Each robust add-on alone, against numbers worked out by hand; and how variants resolve."""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.acil_addons import (
    ADDON_NAMES,
    KestenGain,
    NLMSCritic,
    TDStandardiser,
    TrustRegion,
    WholeCycleScoring,
)
from improper_ros.core.acil_variants import build_acil, paper_deviations, resolve
from improper_ros.core.features import make_features

ZERO = np.zeros(1)


def _config(**overrides) -> ACILConfig:
    settings = dict(features="identity", critic_batch=1, critic_iterations=1, actor_batch=3,
                    theta_init=[0.0, 0.0], algorithm="ac", actor_step_size=0.09)
    settings.update(overrides)
    return ACILConfig(**settings)


def test_nlms_divides_the_critic_step_by_the_mean_squared_feature_norm() -> None:
    learner = ACIL(_config(critic_batch=2, critic_step_size=0.1, discount=0.5), 2, 2, [NLMSCritic()])
    learner.observe(np.array([1.0, 0.0]), 0, -2.0, np.array([0.0, 1.0]))
    learner.observe(np.array([0.0, 2.0]), 1, -4.0, np.array([1.0, 1.0]))
    # w = 0: direction = (1/2)(-2 [1, 0] - 4 [0, 2]) = [-1, -4]; mean ||phi||^2 = (1 + 4) / 2 = 2.5
    np.testing.assert_allclose(learner.critic_weights(), 0.1 * np.array([-1.0, -4.0]) / (2.5 + 1e-8))


def test_td_standardiser_centres_and_scales_the_actor_errors() -> None:
    learner = ACIL(_config(), 2, 1, [TDStandardiser()])
    learner.observe(ZERO, 0, 0.0, ZERO)  # critic batch with E = 0 leaves w = 0
    for m, r in [(0, 1.0), (1, -1.0), (0, 2.0)]:
        learner.observe(ZERO, m, r, ZERO)
    # E = (1, -1, 2): mean 2/3, std sqrt(14)/3; standardised z = (1/3, -5/3, 4/3) / (sqrt(14)/3)
    z = np.array([1.0, -5.0, 4.0]) / np.sqrt(14.0)
    psi = np.array([[0.5, -0.5], [-0.5, 0.5], [0.5, -0.5]])  # pi = (1/2, 1/2)
    np.testing.assert_allclose(learner.theta, 0.09 / 3 * z @ psi, rtol=1e-7)
    assert learner.stats()["td_error_scale"] == pytest.approx(np.std([1.0, -1.0, 2.0]))  # before standardising


def test_whole_cycle_scores_the_critic_phase_too() -> None:
    """Rewards (3, 1, 4) give a step that is zero for no reading: dropping the rewards (0), the critic
    row (the plain step over 3) or only the critic row's reward (0.075) each gives another theta."""
    learner = ACIL(_config(actor_batch=2), 2, 1, [WholeCycleScoring()])
    learner.observe(ZERO, 1, 3.0, ZERO)  # critic phase: w += beta E phi = 0 (phi = 0), kept for the actor
    assert learner.pending_transitions() == 1
    learner.observe(ZERO, 0, 1.0, ZERO)
    learner.observe(ZERO, 0, 4.0, ZERO)
    # three scored rows, E = r: (3, 1, 4) with psi (-1/2, 1/2), (1/2, -1/2), (1/2, -1/2):
    # sum E psi = (-3 + 1 + 4) / 2 (1, -1) = (1, -1); alpha/3 of it
    np.testing.assert_allclose(learner.theta, [0.03, -0.03], rtol=1e-12)
    plain = ACIL(_config(actor_batch=2), 2, 1)
    for m, r in [(1, 3.0), (0, 1.0), (0, 4.0)]:
        plain.observe(ZERO, m, r, ZERO)
    # the paper's actor sees only its own two: 0.09/2 (1 + 4) (1/2, -1/2)
    np.testing.assert_allclose(plain.theta, [0.1125, -0.1125], rtol=1e-12)
    assert learner.pending_transitions() == plain.pending_transitions() == 0


def test_kesten_gain_grows_on_agreement_and_shrinks_on_disagreement() -> None:
    kesten = KestenGain(min_gain=0.3, up=1.2, down=0.7)
    kesten.resize(2)
    np.testing.assert_allclose(kesten.actor_step(np.array([1.0, -1.0])), [1.0, -1.0])  # no history: gain 1
    np.testing.assert_allclose(kesten.actor_step(np.array([2.0, 1.0])), [2.0, 0.7])  # agree (capped 1), flip
    np.testing.assert_allclose(kesten.actor_step(np.array([-1.0, -1.0])), [-0.7, -0.49])  # flip, flip
    np.testing.assert_allclose(kesten.actor_step(np.array([1.0, 1.0])), [0.49, 0.343])  # flip, flip
    np.testing.assert_allclose(kesten.actor_step(np.array([1.0, 1.0])), [0.588, 0.4116])  # agree: x 1.2
    kesten.actor_step(np.array([-1.0, -1.0]))
    np.testing.assert_allclose(kesten.gain, [0.4116, 0.30])  # 0.4116 * 0.7 = 0.288 floors at min_gain 0.3


def test_trust_region_caps_the_largest_coordinate() -> None:
    region = TrustRegion(radius=0.15)
    np.testing.assert_allclose(region.actor_step(np.array([0.3, -0.1])), [0.15, -0.05])  # scaled as a whole
    np.testing.assert_allclose(region.actor_step(np.array([0.1, -0.05])), [0.1, -0.05])  # inside: unchanged
    learner = ACIL(_config(actor_step_size=9.0), 2, 1, [TrustRegion(0.15)])
    for m, r in [(0, 0.0), (0, 1.0), (1, -1.0), (0, 2.0)]:
        learner.observe(ZERO, m, r, ZERO)
    np.testing.assert_allclose(learner.theta, [0.15, -0.15])  # 9/3 * 4 * (1/2, -1/2) = (6, -6), capped


def test_quadratic_features_by_hand() -> None:
    phi = make_features("quadratic", 2, 10.0)(np.array([[10.0, 20.0]]))
    # x = (1, 2): upper triangle of x x^T (x0 x0, x0 x1, x1 x1), then x, then 1
    np.testing.assert_allclose(phi, [[1.0, 2.0, 4.0, 1.0, 2.0, 1.0]])
    np.testing.assert_allclose(make_features("buffer_scaled", 2, 1000.0)(np.array([[10.0, 20.0]])), [[0.01, 0.02]])


def test_variants_resolve_to_the_paper_or_to_every_addon() -> None:
    paper = resolve({"variant": "paper"})
    assert (paper["actor_step_size"], paper["critic_step_size"], paper["fisher_regularization"],
            paper["actor_batch"], paper["critic_batch"], paper["critic_iterations"]) == (1e-4, 1e-3, 0.1, 50, 30, 20)
    assert paper["features"] == "buffer_scaled" and paper["robust_addons"] == ()
    assert paper_deviations({"variant": "paper"}) == {}
    assert paper_deviations({"variant": "paper", "actor_step_size": 0.01}) == {"actor_step_size": (0.01, 1e-4)}
    robust = build_acil("nac", 2, 2, {})
    assert [a.name for a in robust.addons] == [n for n in ADDON_NAMES if n != "quadratic"]
    assert robust.config.features == "quadratic"
    subset = build_acil("nac", 2, 2, {"robust_addons": ["nlms", "trust_region"]})
    assert [a.name for a in subset.addons] == ["nlms", "trust_region"] and subset.config.features == "scaled"
    with pytest.raises(ValueError, match="quadratic"):
        resolve({"robust_addons": ["quadratic"], "features": "identity"})
    with pytest.raises(ValueError, match="unknown robust_addons"):
        resolve({"robust_addons": ["bogus"]})
