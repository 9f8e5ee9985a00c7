"""LQR on the linearised cartpole: the DARE gain, its stability, and perturbations."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from improper_ros.envs.cartpole import CartpoleEnv
from improper_ros.policies.lqr import (
    CartpoleModel,
    LQRController,
    absolute_perturbed_gain,
    closed_loop_spectral_radius,
    continuous_model,
    default_cost,
    linearised_model,
    lqr_gain,
    perturb_gain,
    perturbed_gain,
)

MODEL = linearised_model(CartpoleModel(), 0.02)


def test_discretisation_is_zero_order_hold() -> None:
    a, b = continuous_model(CartpoleModel())
    np.testing.assert_allclose(MODEL.ad, scipy.linalg.expm(a * 0.02))
    # B_d = int_0^dt exp(A t) B dt = sum_k A^k B dt^(k+1) / (k+1)!
    series = sum(
        np.linalg.matrix_power(a, k) @ b * 0.02 ** (k + 1) / math.factorial(k + 1)
        for k in range(10)
    )
    np.testing.assert_allclose(MODEL.bd, series, rtol=1e-10, atol=1e-14)


def test_gain_satisfies_the_riccati_equation_and_is_optimal() -> None:
    q, r = default_cost()
    gain = lqr_gain(MODEL, q, r)
    p = scipy.linalg.solve_discrete_are(MODEL.ad, MODEL.bd, q, np.array([[r]]))
    a, b = MODEL.ad, MODEL.bd
    k = gain.reshape(1, -1)
    # Bellman identity for the closed loop: P = Q + K^T R K + (A - B K)^T P (A - B K)
    closed = a - b @ k
    np.testing.assert_allclose(p, q + r * k.T @ k + closed.T @ p @ closed, rtol=1e-8, atol=1e-8)
    # and any other gain costs more from some state
    other = gain * 1.05
    closed_other = a - b @ other.reshape(1, -1)
    p_other = scipy.linalg.solve_discrete_lyapunov(
        closed_other.T, q + r * np.outer(other, other)
    )
    assert np.min(np.linalg.eigvalsh(p_other - p)) > -1e-9
    assert np.trace(p_other) > np.trace(p)


def test_closed_loop_is_stable_on_model_and_in_pybullet() -> None:
    gain = lqr_gain(MODEL)
    assert closed_loop_spectral_radius(MODEL, gain) < 1.0
    controller = LQRController(gain)
    with CartpoleEnv(seed=3) as env:
        for trial in range(5):
            state = env.reset(seed=trial)
            fell = truncated = False
            while not (fell or truncated):
                state, _, fell, truncated = env.step(controller(state))
            assert truncated and not fell
            assert np.linalg.norm(state) < 1e-2


def test_signs_of_the_gain_push_under_the_falling_pole() -> None:
    controller = LQRController(lqr_gain(MODEL))
    assert controller(np.array([0.0, 0.0, 0.05, 0.0])) > 0.0  # tip towards +x: push +x


def test_perturbation_is_relative_seeded_and_mirrored() -> None:
    gain = lqr_gain(MODEL)
    plus = perturbed_gain(gain, 0.7, +1, seed=11)
    minus = perturbed_gain(gain, 0.7, -1, seed=11)
    np.testing.assert_allclose((plus + minus) / 2, gain)
    np.testing.assert_allclose(plus, perturbed_gain(gain, 0.7, +1, seed=11))
    delta = (plus - gain) / np.abs(gain)
    np.testing.assert_allclose(delta / 0.7, np.random.default_rng(11).standard_normal(4))
    # the table's Delta: both perturbed gains unstable on the linearised model
    assert closed_loop_spectral_radius(MODEL, plus) > 1.0
    assert closed_loop_spectral_radius(MODEL, minus) > 1.0
    with pytest.raises(ValueError):
        perturbed_gain(gain, 0.7, 0, seed=1)


def test_absolute_perturbation_is_the_papers_seeded_and_mirrored() -> None:
    gain = lqr_gain(MODEL)
    plus = absolute_perturbed_gain(gain, 0.1, +1, seed=3)
    minus = absolute_perturbed_gain(gain, 0.1, -1, seed=3)
    np.testing.assert_allclose((plus + minus) / 2, gain)
    # Delta_i = std N(0, 1): independent of |K_i|, the same draw as the relative form's
    np.testing.assert_allclose((plus - gain) / 0.1, np.random.default_rng(3).standard_normal(4))
    np.testing.assert_array_equal(perturb_gain(gain, "absolute", 0.1, +1, 3), plus)
    np.testing.assert_array_equal(perturb_gain(gain, "relative", 0.7, -1, 11), perturbed_gain(gain, 0.7, -1, 11))
    with pytest.raises(ValueError, match="perturbation"):
        perturb_gain(gain, "multiplicative", 0.1, +1, 3)
    with pytest.raises(ValueError, match="scale"):
        absolute_perturbed_gain(gain, -0.1, +1, 3)


def test_force_limit_clips() -> None:
    controller = LQRController(np.array([0.0, 0.0, -100.0, 0.0]), force_limit=3.0)
    assert controller(np.array([0.0, 0.0, 1.0, 0.0])) == 3.0
    assert controller(np.array([0.0, 0.0, -1.0, 0.0])) == -3.0
