"""CartpoleEnv: state layout, sign conventions, reward, falls, limits, independence."""

from __future__ import annotations

import math

import numpy as np
import pytest

from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv
from improper_ros.policies.lqr import linearised_model


@pytest.fixture
def env():
    with CartpoleEnv(seed=0) as cartpole:
        yield cartpole


def test_push_to_plus_x_moves_cart_to_plus_x_and_tilts_pole_back(env) -> None:
    env.reset(state=np.zeros(4))
    state, *_ = env.step(10.0)
    assert state[0] > 0.0 and state[1] > 0.0
    assert state[2] < 0.0 and state[3] < 0.0  # the tip lags behind the cart


def test_positive_theta_tilts_tip_to_plus_x_and_falls_that_way(env) -> None:
    env.reset(state=[0.0, 0.0, 0.02, 0.0])
    for _ in range(10):
        state, *_ = env.step(0.0)
    assert state[2] > 0.02 and state[3] > 0.0  # gravity pulls it further out


def test_upright_at_rest_stays_put_without_motors_or_damping(env) -> None:
    env.reset(state=np.zeros(4))
    for _ in range(50):
        state, reward, fell, _ = env.step(0.0)
    np.testing.assert_allclose(state, 0.0, atol=1e-9)
    assert reward == pytest.approx(0.0) and not fell


def test_one_step_matches_the_linearised_model(env) -> None:
    model = linearised_model(env.model(), env.config.dt)
    start = np.array([0.01, 0.02, 0.02, -0.03])
    env.reset(state=start)
    state, *_ = env.step(0.5)
    np.testing.assert_allclose(state, model.ad @ start + model.bd.ravel() * 0.5, atol=5e-4)


def test_reward_is_negative_quadratic_cost_minus_fall_penalty() -> None:
    config = CartpoleConfig(fall_penalty=7.0)
    q = np.diag([1.0, 2.0, 3.0, 4.0])
    with CartpoleEnv(config, q=q, r=0.5) as env:
        env.reset(state=[0.1, 0.0, 0.05, 0.0])
        state, reward, fell, _ = env.step(2.0)
        assert not fell
        assert reward == pytest.approx(-(state @ q @ state + 0.5 * 4.0))
        env.reset(state=[0.0, 0.0, math.radians(11.9), 1.0])
        state, reward, fell, truncated = env.step(0.0)
        assert fell and not truncated and env.done
        assert reward == pytest.approx(-(state @ q @ state) - 7.0)
        with pytest.raises(RuntimeError):
            env.step(0.0)


def test_step_limit_truncates() -> None:
    with CartpoleEnv(CartpoleConfig(max_steps=3)) as env:
        env.reset(state=np.zeros(4))
        flags = [env.step(0.0)[3] for _ in range(3)]
    assert flags == [False, False, True]


def test_seeded_resets_repeat_and_stay_in_range(env) -> None:
    first = env.reset(seed=42)
    again = env.reset(seed=42)
    np.testing.assert_allclose(first, again)
    assert np.all(np.abs(first) <= env.config.initial_range)


def test_two_envs_do_not_share_physics() -> None:
    with CartpoleEnv() as pushed, CartpoleEnv() as idle:
        pushed.reset(state=np.zeros(4))
        idle.reset(state=np.zeros(4))
        pushed.step(20.0)
        state, *_ = idle.step(0.0)
    np.testing.assert_allclose(state, 0.0, atol=1e-12)


def test_long_pole_urdf_reports_paper_half_length() -> None:
    with CartpoleEnv(CartpoleConfig(urdf="paper")) as env:
        model = env.model()
    assert model.pole_half_length == pytest.approx(1.0)
    assert model.cart_mass == pytest.approx(1.0) and model.pole_mass == pytest.approx(0.1)


def test_actuator_noise_changes_the_trajectory_but_not_the_charged_force() -> None:
    with CartpoleEnv(CartpoleConfig(actuator_noise_std=1.0), seed=1) as env:
        env.reset(state=np.zeros(4))
        state, reward, *_ = env.step(0.0)
    assert abs(state[1]) > 0.0
    assert reward == pytest.approx(-(state @ env.q @ state))
