"""The paper's ACIL maths against numbers worked out by hand, plus determinism and checkpoints."""

from __future__ import annotations

import json

import numpy as np
import pytest

from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.acil_variants import build_acil
from improper_ros.core.mixture import fisher_information, score, softmax
from improper_ros.envs.queues import QueueNetworkConfig
from improper_ros.experiments.paper.queue_run import run_queue


def test_softmax_score_and_fisher_by_hand():
    probs = np.array([0.5, 0.3, 0.2])
    np.testing.assert_allclose(score(1, probs), [-0.5, 0.7, -0.2])
    np.testing.assert_allclose(fisher_information(probs), [
        [0.25, -0.15, -0.10],
        [-0.15, 0.21, -0.06],
        [-0.10, -0.06, 0.16],
    ])
    # and F really is E_m[psi psi^T]
    expected = sum(p * np.outer(score(m, probs), score(m, probs)) for m, p in enumerate(probs))
    np.testing.assert_allclose(fisher_information(probs), expected)
    np.testing.assert_allclose(softmax(np.log(probs) + 7.0), probs)


def test_one_critic_update_by_hand():
    # phi(s) = s, gamma = 0.5, beta = 0.1, H = 2; two critic batches so w is non-zero in the second
    config = ACILConfig(features="identity", critic_step_size=0.1, discount=0.5, critic_batch=2, critic_iterations=2)
    learner = ACIL(config, num_controllers=2, state_dim=2)
    learner.observe(np.array([1.0, 0.0]), 0, -2.0, np.array([0.0, 1.0]))
    learner.observe(np.array([0.0, 2.0]), 1, -4.0, np.array([1.0, 1.0]))
    # w = 0: E = r; w = 0.1/2 * (-2*[1,0] + -4*[0,2]) = [-0.1, -0.4]
    np.testing.assert_allclose(learner.w, [-0.1, -0.4])
    learner.observe(np.array([1.0, 1.0]), 0, -1.0, np.array([2.0, 0.0]))
    learner.observe(np.array([0.0, 1.0]), 1, 0.0, np.array([0.0, 0.0]))
    # E1 = -1 + 0.5*(-0.2) - (-0.5) = -0.6 ; E2 = 0 + 0 - (-0.4) = 0.4
    # w += 0.05 * (-0.6*[1,1] + 0.4*[0,1]) = [-0.03, -0.01]
    np.testing.assert_allclose(learner.w, [-0.13, -0.41])
    assert learner.phase == "actor"


def test_one_nac_step_is_regularised_natural_gradient_by_hand():
    config = ACILConfig(features="identity", actor_step_size=0.09, fisher_regularization=0.1, critic_batch=1,
                        critic_iterations=1, actor_batch=3, theta_init=[0.0, 0.0])
    learner = ACIL(config, num_controllers=2, state_dim=1)
    zero = np.zeros(1)
    learner.observe(zero, 0, 0.0, zero)  # critic batch with E = 0 leaves w = 0
    assert learner.phase == "actor"
    for m, r in [(0, 1.0), (1, -1.0), (0, 2.0)]:
        learner.observe(zero, m, r, zero)
    # pi = (1/2, 1/2): psi = +-(1/2, -1/2); E = r (w = 0)
    # g = alpha/3 * sum E psi = 0.03 * (2, -2);  F = (1/3) sum psi psi^T = [[.25, -.25], [-.25, .25]]
    # (F + 0.1 I) has eigenvalue 0.6 on (1, -1): step = 0.06/0.6 * (1, -1) = (0.1, -0.1)
    assert learner.actor_updates == 1
    np.testing.assert_allclose(learner.theta[0] - learner.theta[1], 0.2)
    np.testing.assert_allclose(learner.probabilities(), softmax(np.array([0.1, -0.1])))
    assert learner.last_td_scale == pytest.approx(np.std([1.0, -1.0, 2.0]))


def test_ac_step_is_plain_gradient():
    config = ACILConfig(features="identity", algorithm="ac", actor_step_size=0.09, critic_batch=1,
                        critic_iterations=1, actor_batch=3, theta_init=[0.0, 0.0])
    learner = ACIL(config, 2, 1)
    zero = np.zeros(1)
    for m, r in [(0, 0.0), (0, 1.0), (1, -1.0), (0, 2.0)]:
        learner.observe(zero, m, r, zero)
    np.testing.assert_allclose(learner.theta[0] - learner.theta[1], 0.12)  # 2 * 0.03 * 2


SETTINGS = {"robust": {"variant": "robust"}, "paper": {"variant": "paper", "actor_step_size": 0.05}}


def _trajectory(seed: int, settings: dict) -> np.ndarray:
    run = run_queue(QueueNetworkConfig(rates=(0.4, 0.3)), ("serve:0", "serve:1"),
                    lambda m, d: build_acil("nac", m, d, settings), 5_000, seed, record_every=50)
    return np.array(run.probabilities)


@pytest.mark.parametrize("variant", ["robust", "paper"])
def test_same_seed_same_trajectory(variant):
    a, b = _trajectory(3, SETTINGS[variant]), _trajectory(3, SETTINGS[variant])
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, _trajectory(4, SETTINGS[variant]))
    assert np.ptp(a[:, 0]) > 0  # it did learn something, so equality is not vacuous


@pytest.mark.parametrize("variant", ["robust", "paper"])
def test_checkpoint_round_trip_continues_identically(variant):
    settings = {**SETTINGS[variant], "theta_init": [0.3, 0.0, -0.2]}
    rng = np.random.default_rng(0)
    transitions = [
        (rng.integers(0, 9, 2).astype(float), int(rng.integers(3)), -float(rng.integers(0, 20)),
         rng.integers(0, 9, 2).astype(float))
        for _ in range(2_000)
    ]
    original = build_acil("nac", 3, 2, settings)
    cut = 1_237  # mid-batch, so the pending rows must survive too
    for t in transitions[:cut]:
        original.observe(*t)
    restored = build_acil("nac", 3, 2, settings)
    restored.load_state_dict(json.loads(json.dumps(original.state_dict())))
    for t in transitions[cut:]:
        original.observe(*t)
        restored.observe(*t)
        np.testing.assert_array_equal(original.theta, restored.theta)
    np.testing.assert_array_equal(original.w, restored.w)
    assert original.steps == restored.steps == 2_000
    assert original.actor_updates == restored.actor_updates > 0
    assert original.state_dict() == restored.state_dict()


def test_checkpoint_of_another_learner_is_refused_saying_why():
    learner = build_acil("nac", 2, 2, {})
    with pytest.raises(ValueError, match="controllers 2"):
        build_acil("nac", 3, 2, {}).load_state_dict(learner.state_dict())
    with pytest.raises(ValueError, match="addons"):
        build_acil("nac", 2, 2, {"robust_addons": ["nlms", "quadratic"]}).load_state_dict(learner.state_dict())
    with pytest.raises(ValueError, match="features 'quadratic'"):
        ACIL(ACILConfig(), 2, 2).load_state_dict(learner.state_dict())
