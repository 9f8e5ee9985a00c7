"""SPGE with the paper's settings on the cartpole, all rollouts of one update simulated at once.

Why: the paper variant moves theta by eta * 10 = 1e-3 per update (normalised
GradValue) and one update costs #runs x #rollouts x (lt + 1) = 3100 steps, so
showing that it needs >= 100x the default's ~1e5 steps means simulating ~1e7
cartpole steps. pybullet through Python manages ~2e4 steps/s on one core
(8 minutes); the default variant keeps using pybullet.

What is the same as `run_trial(case, "spge", "paper", ...)`:
- the dynamics: the URDF's cart and pole as a 2-DOF rigid body (mass matrix
  from the cart mass, pole mass, COM distance l and pole inertia that pybullet
  reports), integrated with pybullet's semi-implicit Euler at dt / substeps
  with the force held over dt; test_paper_batched_cartpole checks this against
  CartpoleEnv to ~1e-15 per step;
- reward, fall test and fall penalty of CartpoleEnv, starts U(-r, r)^4;
- SPGE itself: GradEst's directions from the same seeded generator in the same
  order as core.spge.SPGE, core.spge.grad_value, the normalisation to
  gradient_norm, theta += eta * GradValue, a rollout ending on a fall or after
  lt + 1 rewards, and the mixture drawn afresh at every step.
Only the random streams of controller draws and starts differ from the
sequential runner (a different seed, not a different distribution).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from improper_ros.core.mixture import softmax
from improper_ros.core.spge import SPGEConfig, grad_value, random_direction


class BatchedCartpole:
    """N independent cartpoles with CartpoleEnv's physics, reward and fall test."""

    def __init__(self, env: Any) -> None:
        model = env.model()
        config = env.config
        if config.actuator_noise_std > 0.0 or config.process_noise_std > 0.0:
            raise ValueError("the batched cartpole models the noiseless simulator only")
        self.mc, self.mp, self.l = model.cart_mass, model.pole_mass, model.pole_half_length
        self.g, self.inertia = model.gravity, model.pole_inertia
        self.h = config.dt / config.substeps
        self.substeps = config.substeps
        self.config = config
        self.q, self.r = np.asarray(env.q, dtype=float), float(env.r)

    def step(self, states: np.ndarray, forces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(next states, rewards, fell) of N x 4 states under N forces held over dt."""
        if self.config.force_limit is not None:
            forces = np.clip(forces, -self.config.force_limit, self.config.force_limit)
        x, xd, th, thd = (states[:, i].copy() for i in range(4))
        mc, mp, ml = self.mc, self.mp, self.mp * self.l
        a22 = self.inertia + mp * self.l * self.l
        for _ in range(self.substeps):
            c, s = np.cos(th), np.sin(th)
            # M(q) [x'', th''] = [F + m l sin(th) th'^2, m g l sin(th)], M = [[mc+mp, ml c], [ml c, I + m l^2]]
            a12 = ml * c
            b1 = forces + ml * s * thd * thd
            b2 = ml * self.g * s
            det = (mc + mp) * a22 - a12 * a12
            xdd = (a22 * b1 - a12 * b2) / det
            thdd = ((mc + mp) * b2 - a12 * b1) / det
            # semi-implicit Euler, as btMultiBody: velocities first, positions with the new velocities
            xd = xd + self.h * xdd
            thd = thd + self.h * thdd
            x = x + self.h * xd
            th = th + self.h * thd
        nxt = np.stack([x, xd, th, thd], axis=1)
        fell = (np.abs(th) > self.config.theta_limit) | (np.abs(x) > self.config.x_limit)
        rewards = -(np.einsum("ni,ij,nj->n", nxt, self.q, nxt) + self.r * forces * forces)
        return nxt, rewards - self.config.fall_penalty * fell, fell


def sample_batch(probs: np.ndarray, uniforms: np.ndarray) -> np.ndarray:
    """core.mixture.sample row by row: the first m with uniform < cumsum(probs)[m]."""
    cumulative = np.cumsum(probs, axis=1)
    return np.minimum((uniforms[:, None] >= cumulative[:, :-1]).sum(axis=1), probs.shape[1] - 1)


def spge_cartpole_trial(
    config: SPGEConfig, gains: list[np.ndarray], env: Any, budget: int, seed: int, record_every: int,
) -> tuple[list[int], np.ndarray, int]:
    """(checkpoints, mixture pi_theta at each, steps simulated) of SPGE for >= budget steps."""
    if config.antithetic:
        raise ValueError("the batched runner implements the paper's one-sided GradEst only")
    if config.rollout_length + 1 > env.config.max_steps:
        raise ValueError("rollouts longer than the episode cap are not modelled")
    sim = BatchedCartpole(env)
    m = len(gains)
    k = np.stack(gains)
    rng = np.random.default_rng(seed)  # SPGE's generator: same seed and draw order as core.spge.SPGE
    draws = np.random.default_rng(seed + 7)  # controller draws and starts
    theta = np.ones(m) if config.theta_init is None else np.asarray(config.theta_init, dtype=float)
    current = random_direction(rng, m)
    alpha, n = config.alpha(), config.runs * config.rollouts
    discounts = config.discount ** np.arange(config.rollout_length + 1)
    update_steps, thetas, steps = [0], [theta.copy()], 0
    while steps < budget:
        directions = np.array([current] + [random_direction(rng, m) for _ in range(config.runs - 1)])
        probs = np.stack([softmax(theta + alpha * u) for u in directions]).repeat(config.rollouts, axis=0)
        r = env.config.initial_range
        states = draws.uniform(-r, r, size=(n, 4))
        alive = np.ones(n, dtype=bool)
        returns = np.zeros(n)
        for t in range(config.rollout_length + 1):
            chosen = sample_batch(probs, draws.random(n))
            forces = -np.einsum("ni,ni->n", k[chosen], states)
            states, rewards, fell = sim.step(states, forces)
            returns += np.where(alive, discounts[t] * rewards, 0.0)
            steps += int(alive.sum())
            alive &= ~fell
            if not alive.any():
                break
        gradient = grad_value(returns.reshape(config.runs, config.rollouts).mean(axis=1), directions, alpha)
        norm = float(np.linalg.norm(gradient))
        if config.gradient_norm is not None and norm > 0.0:
            gradient = gradient * (config.gradient_norm / norm)
        theta = theta + config.learning_rate * gradient
        current = random_direction(rng, m)
        update_steps.append(steps)
        thetas.append(theta.copy())
    # the mixture at checkpoint c is the one after the last update completed by step c (as in run_trial)
    checkpoints = list(range(0, budget + 1, record_every))
    index = np.searchsorted(np.asarray(update_steps), checkpoints, side="right") - 1
    mixtures = np.stack([softmax(thetas[i]) for i in index])
    return checkpoints, mixtures, steps
