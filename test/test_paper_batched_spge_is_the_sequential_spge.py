"""The batched cartpole is CartpoleEnv step for step, and batched SPGE is the sequential run_trial's SPGE."""

from __future__ import annotations

import math

import numpy as np

from improper_ros.core.mixture import sample
from improper_ros.core.spge import SPGEConfig
from improper_ros.experiments.paper.batched import BatchedCartpole, sample_batch, spge_cartpole_trial
from improper_ros.experiments.paper.cases import select_cases, two_queue_target
from improper_ros.experiments.paper.runner import make_learner, run_trial


def test_batched_dynamics_reward_and_falls_equal_pybullet() -> None:
    from improper_ros.envs.cartpole import CartpoleEnv

    env = CartpoleEnv()
    try:
        sim = BatchedCartpole(env)
        rng = np.random.default_rng(3)
        starts = rng.uniform(-0.2, 0.2, size=(8, 4))
        forces = rng.uniform(-8.0, 8.0, size=8)
        batched, rewards, fell = sim.step(starts, forces)
        for i in range(8):
            env.reset(state=starts[i])
            state, reward, env_fell, _ = env.step(forces[i])
            assert np.allclose(batched[i], state, atol=1e-12)
            assert math.isclose(rewards[i], reward, abs_tol=1e-9)
            assert bool(fell[i]) == env_fell
    finally:
        pybullet_disconnect(env)


def pybullet_disconnect(env: object) -> None:
    import pybullet

    pybullet.disconnect(physicsClientId=env.client)  # type: ignore[attr-defined]


def test_sample_batch_matches_sample() -> None:
    probs = np.array([[0.2, 0.5, 0.3]] * 5)
    uniforms = np.array([0.0, 0.19, 0.2, 0.69, 0.999])
    assert sample_batch(probs, uniforms).tolist() == [sample(probs[0], u) for u in uniforms]


def test_paper_spge_moves_at_most_eta_times_norm_per_update() -> None:
    from improper_ros.envs.cartpole import CartpoleEnv

    env = CartpoleEnv()
    try:
        gains = [np.array([-1.0, -2.0, -25.0, -5.0]), np.array([-0.8, -1.8, -22.0, -4.0])]
        config = SPGEConfig(theta_init=[math.log(0.2), math.log(0.8)], gradient_norm=10.0)
        checkpoints, mixtures, steps = spge_cartpole_trial(config, gains, env, 20_000, seed=0, record_every=500)
    finally:
        pybullet_disconnect(env)
    assert checkpoints[-1] == 20_000 and steps >= 20_000 and len(mixtures) == len(checkpoints)
    # <= 7 updates of |d theta| = 1e-3 each: log-odds move by at most 7 * sqrt(2) * 1e-3
    log_odds = np.log(mixtures[:, 0] / mixtures[:, 1])
    assert np.abs(log_odds - math.log(0.25)).max() <= 7 * math.sqrt(2) * 1e-3 + 1e-12


def test_batched_spge_equals_the_sequential_run_on_the_same_random_streams() -> None:
    """The paper variant of spge_cartpole_corner: run_trial through pybullet one step at a time, and
    spge_cartpole_trial all rollouts of an estimate at once: the same mixture at every checkpoint.

    Measured (seed 3): identical mixtures (largest difference 0.0) while pi moves by 4.9e-4 over the
    run; a learner that did not update would fail the first assertion, a batched runner on other
    random streams the second.
    """
    from improper_ros.envs.cartpole import CartpoleEnv
    from improper_ros.experiments.paper.cartpole_operating_points import OPERATING_POINTS
    from improper_ros.experiments.paper.cartpole_table import design_gains

    case = select_cases(["spge_cartpole_corner"])[0]
    env = CartpoleEnv()
    try:
        gains = design_gains(env, OPERATING_POINTS["harsh"].delta)  # falls early: SPGE has a signal
        named = {"K_opt": gains["K_opt"], "K_opt+Delta": gains["K1"]}
        steps, seed = 12_500, 3  # four full updates of 3,100 steps (fewer if a pole falls) and a part
        sequential = run_trial(case, "spge", "paper", steps, seed, cartpole=(named, env))
        config = make_learner("spge", "paper", case, seed, 4).config
        _, batched, _ = spge_cartpole_trial(config, [named[n] for n in case.controllers], env, steps, seed,
                                            case.record_every)
    finally:
        pybullet_disconnect(env)
    assert np.abs(sequential.probabilities[-1] - sequential.probabilities[0]).max() > 2e-4
    np.testing.assert_allclose(batched, sequential.probabilities, atol=1e-9)


def test_phase_targets_and_phase_cases() -> None:
    assert two_queue_target((0.4, 0.3)) == (0.555, 0.445)
    case = select_cases(["spge_two_queue_varying"])[0]
    phases = case.phases(600)
    assert [p.start for p in phases] == [0, 200, 400] and phases[-1].end == 600
    last = case.phase_case(phases[2])
    assert last.start == phases[1].target and last.rates == (0.49, 0.49) and not last.switches
    assert max(abs(a - b) for a, b in zip(last.start, last.target, strict=True)) > 0.05
