"""GradEst (appendix) is unbiased on a quadratic value, and SPGE steps along it."""

from __future__ import annotations

import numpy as np
import pytest

from improper_ros.core.mixture import softmax
from improper_ros.core.spge import SPGE, SPGEConfig, grad_est, random_direction

CURVATURE = np.array([[2.0, 0.5, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 3.0]])
CENTRE = np.array([0.3, -0.2, 0.1])
THETA = np.array([0.5, 0.1, -0.2])


def quadratic_value(theta: np.ndarray) -> float:
    d = theta - CENTRE
    return -float(d @ CURVATURE @ d)


def true_gradient(theta: np.ndarray) -> np.ndarray:
    return -2.0 * CURVATURE @ (theta - CENTRE)


def test_directions_are_unit_vectors_with_zero_mean() -> None:
    rng = np.random.default_rng(0)
    directions = np.array([random_direction(rng, 3) for _ in range(4000)])
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0)
    np.testing.assert_allclose(directions.mean(axis=0), 0.0, atol=0.03)
    # E[u u^T] = I / M is what makes M / alpha the right scale
    second_moment = directions.T @ directions / len(directions)
    np.testing.assert_allclose(second_moment, np.eye(3) / 3, atol=0.03)


def test_grad_est_mean_matches_true_gradient() -> None:
    rng = np.random.default_rng(1)
    estimates = np.array(
        [grad_est(THETA, alpha=0.3, runs=10, value=quadratic_value, rng=rng) for _ in range(4000)]
    )
    mean = estimates.mean(axis=0)
    stderr = estimates.std(axis=0) / np.sqrt(len(estimates))
    exact = true_gradient(THETA)
    assert np.all(np.abs(mean - exact) < 4.0 * stderr + 1e-9), (mean, exact, stderr)
    # and the test has power: a gradient off by 20% would be rejected
    assert np.all(4.0 * stderr < 0.2 * np.abs(exact))


@pytest.mark.parametrize("antithetic", [False, True])
def test_spge_update_steps_along_unbiased_gradient(antithetic: bool) -> None:
    """One SPGE update from bandit rollouts (reward = V(theta_alpha), done) moves theta
    by eta * GradValue; averaged over learners that is eta * grad V."""
    config = SPGEConfig(
        learning_rate=1.0, runs=4, rollouts=2, perturbation=0.3,
        antithetic=antithetic, theta_init=THETA.tolist(),
    )
    steps = []
    for seed in range(3000):
        learner = SPGE(config, num_controllers=3, seed=seed)
        while learner.state.updates == 0:
            np.testing.assert_allclose(learner.probabilities(), softmax(learner.perturbed_theta()))
            value = quadratic_value(learner.perturbed_theta())
            learner.observe(np.zeros(1), 0, value, np.zeros(1), done=True)
        steps.append(learner.theta - THETA)
    steps = np.array(steps)
    mean = steps.mean(axis=0)
    stderr = steps.std(axis=0) / np.sqrt(len(steps))
    exact = true_gradient(THETA)
    assert np.all(np.abs(mean - exact) < 4.0 * stderr + 1e-9), (mean, exact, stderr)
    assert np.all(4.0 * stderr < 0.25 * np.abs(exact))


def test_rollout_closes_after_lt_plus_one_discounted_rewards() -> None:
    config = SPGEConfig(runs=1, rollouts=2, rollout_length=3, discount=0.5, learning_rate=1.0)
    learner = SPGE(config, num_controllers=2, seed=0)
    asked = []
    for _ in range(4):
        asked.append(learner.restart_probability())
        learner.observe(np.zeros(1), 0, 1.0, np.zeros(1))
    assert asked == [0.0, 0.0, 0.0, 1.0]  # the 4th (lt + 1 = 4) reward ends the rollout: restart after it
    assert learner.state.returns == [pytest.approx(1 + 0.5 + 0.25 + 0.125)]


def test_gradient_normalisation_fixes_step_length() -> None:
    config = SPGEConfig(runs=2, rollouts=1, learning_rate=0.01, gradient_norm=10.0)
    learner = SPGE(config, num_controllers=2, seed=3)
    before = learner.theta
    for reward in (5.0, -3.0):
        learner.observe(np.zeros(1), 0, reward, np.zeros(1), done=True)
    assert np.linalg.norm(learner.theta - before) == pytest.approx(0.1)


def test_state_dict_round_trip_replays_the_same_directions() -> None:
    config = SPGEConfig(runs=3, rollouts=2)
    learner = SPGE(config, num_controllers=2, seed=5)
    learner.observe(np.zeros(1), 0, 1.0, np.zeros(1), done=True)
    saved = learner.state_dict()
    clone = SPGE(config, num_controllers=2, seed=99)
    clone.load_state_dict(saved)
    for reward in (2.0, 3.0, 4.0, 5.0, 6.0, 7.0):
        for learner_ in (learner, clone):
            learner_.observe(np.zeros(1), 0, reward, np.zeros(1), done=True)
        np.testing.assert_allclose(learner.probabilities(), clone.probabilities())
    assert learner.state.updates == clone.state.updates == 1
