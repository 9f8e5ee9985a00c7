"""One contextual AC step and one NAC step of ACIL, with Theta, psi and F worked out by hand.

Two controllers, policy_features bias_state on a one-number state with scale 2, so
f(s) = [1, s / 2] (d = 2) and Theta is 2 x 2, flat (Theta_00, Theta_01, Theta_10, Theta_11).
Theta_0 = [[0, 0.5], [0, -0.5]]: the logits are (s / 4, -s / 4).

The actor batch (B = 2), after one critic batch at s = s' = 0 that leaves w = 0 (so E = r):
  row 1: s = 2,  m = 0, r = 2   f = [1, 1],  logits (0.5, -0.5), pi = (1 - q, q)
  row 2: s = -2, m = 1, r = 1   f = [1, -1], logits (-0.5, 0.5), pi = (q, 1 - q)
with q = 1 / (1 + e) = sigma(-1). The scores psi = (e_m - pi(. | s)) (x) f(s):
  psi_1 = (q, -q) (x) [1, 1]  = q (1, 1, -1, -1)
  psi_2 = (-q, q) (x) [1, -1] = q (-1, 1, 1, -1)
orthogonal, each of squared length 4 q^2. F = (psi_1 psi_1^T + psi_2 psi_2^T) / 2 =
q^2 [[1, 0, -1, 0], [0, 1, 0, -1], [-1, 0, 1, 0], [0, -1, 0, 1]], which is 2 q^2 on psi_1 and psi_2.
  AC:  step = alpha / 2 (2 psi_1 + psi_2) = alpha q / 2 (1, 3, -1, -3)
  NAC: the same g lies in span(psi_1, psi_2), so (F + lambda I)^-1 g = g / (2 q^2 + lambda).
"""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.contextual_policy import ContextualPolicy
from improper_ros.core.mixture import softmax

Q = 1.0 / (1.0 + np.e)
THETA_0 = [0.0, 0.5, 0.0, -0.5]
ROWS = [(np.array([2.0]), 0, 2.0), (np.array([-2.0]), 1, 1.0)]
ALPHA, LAMBDA = 0.2, 0.1


def _one_step(algorithm: str, lam: float = LAMBDA) -> ACIL:
    config = ACILConfig(algorithm=algorithm, features="identity", actor_step_size=ALPHA,
                        fisher_regularization=lam, critic_batch=1, critic_iterations=1, actor_batch=2,
                        theta_init=THETA_0, policy_features="bias_state", policy_feature_scale=2.0)
    learner = ACIL(config, num_controllers=2, state_dim=1)
    zero = np.zeros(1)
    learner.observe(zero, 0, 0.0, zero)  # the critic batch: E phi(s) = 0 at s = 0, w stays 0
    assert learner.phase == "actor" and np.all(learner.w == 0.0)
    for s, m, r in ROWS:
        learner.observe(s, m, r, zero)  # probs_used None: the learner's own pi_Theta(. | s)
    assert learner.actor_updates == 1
    return learner


def test_policy_probabilities_score_and_fisher_by_hand() -> None:
    policy = ContextualPolicy("bias_state", 2.0, num_controllers=2, state_dim=1)
    theta = policy.initial_theta(THETA_0)
    np.testing.assert_allclose(policy.probabilities(theta, [2.0]), [1 - Q, Q])
    np.testing.assert_allclose(policy.probabilities(theta, [-2.0]), [Q, 1 - Q])
    stationary = np.array([[1 - (1 - Q), -Q], [-Q, 1 - (1 - Q)]])  # e_m - pi(. | s) of the two rows
    psi = policy.score(stationary, [np.array([2.0]), np.array([-2.0])])
    np.testing.assert_allclose(psi, Q * np.array([[1, 1, -1, -1], [-1, 1, 1, -1]]))
    np.testing.assert_allclose(psi.T @ psi / 2, Q**2 * np.array(
        [[1, 0, -1, 0], [0, 1, 0, -1], [-1, 0, 1, 0], [0, -1, 0, 1]]), atol=1e-15)
    # the bias column alone is the stationary mixture in every state
    bias_only = policy.initial_theta([0.3, -0.2])
    np.testing.assert_array_equal(bias_only, [0.3, 0.0, -0.2, 0.0])
    np.testing.assert_allclose(policy.probabilities(bias_only, [7.0]), softmax(np.array([0.3, -0.2])))


def test_one_contextual_ac_step_by_hand() -> None:
    learner = _one_step("ac")
    expected = np.array(THETA_0) + ALPHA * Q / 2 * np.array([1, 3, -1, -3])
    np.testing.assert_allclose(learner.theta, expected, rtol=1e-12)
    # and the mixture it now samples from in s = 2: softmax(Theta_1 f(2))
    theta = expected.reshape(2, 2)
    np.testing.assert_allclose(learner.probabilities(np.array([2.0])), softmax(theta @ [1.0, 1.0]))


@pytest.mark.parametrize("lam", [LAMBDA, 1.0])
def test_one_contextual_nac_step_by_hand(lam: float) -> None:
    learner = _one_step("nac", lam)
    g = ALPHA * Q / 2 * np.array([1, 3, -1, -3])
    np.testing.assert_allclose(learner.theta, np.array(THETA_0) + g / (2 * Q**2 + lam), rtol=1e-12)
    assert learner.num_controllers == 2 and learner.policy_dim == 2
