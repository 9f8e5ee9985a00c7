"""The batched cartpole is CartpoleEnv step for step; the phase rule credits only earned convergence."""

from __future__ import annotations

import math

import numpy as np

from improper_ros.core.mixture import sample
from improper_ros.core.spge import SPGEConfig
from improper_ros.experiments.paper.batched import BatchedCartpole, sample_batch, spge_cartpole_trial
from improper_ros.experiments.paper.cases import select_cases, two_queue_target
from improper_ros.experiments.paper.stats import phase_hit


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


def test_phase_hit_needs_entry_after_the_switch_and_a_hold() -> None:
    steps = list(range(0, 2100, 100))
    target = (0.5, 0.5)
    still = np.tile([0.5, 0.5], (len(steps), 1))
    assert phase_hit(steps, still, target, 0, 2000) == {"hit": None, "started_inside": True}
    p = np.clip(0.9 - 0.05 * np.arange(len(steps)), 0.5, 1.0)
    moving = np.stack([p, 1 - p], axis=1)
    assert phase_hit(steps, moving, target, 0, 2000)["hit"] == 800  # p = 0.5 at step 800 (0.55 is not < 0.05 off)
    blip = moving.copy()
    blip[12] = [0.9, 0.1]  # leaves the band inside the hold window: the hit moves past it
    assert phase_hit(steps, blip, target, 0, 2000)["hit"] == 1300
    assert phase_hit(steps, moving, target, 0, 500)["hit"] is None  # the next switch came first


def test_phase_targets_and_phase_cases() -> None:
    assert two_queue_target((0.4, 0.3)) == (0.555, 0.445)
    case = select_cases(["spge_two_queue_varying"])[0]
    phases = case.phases(600)
    assert [p.start for p in phases] == [0, 200, 400] and phases[-1].end == 600
    last = case.phase_case(phases[2])
    assert last.start == phases[1].target and last.rates == (0.49, 0.49) and not last.switches
    assert max(abs(a - b) for a, b in zip(last.start, last.target, strict=True)) > 0.05
