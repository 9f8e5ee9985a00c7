"""SPGE on the cartpole with every rollout of one estimate simulated at once (numpy, no pybullet).

Why: the paper variant moves theta by eta * 10 = 1e-3 per update (normalised GradValue) and one
update costs #runs x #rollouts x (lt + 1) = 3100 steps, so showing that it needs >= 100x the
default's ~1e5 steps means simulating ~1e7 cartpole steps. pybullet through Python manages ~2e4
steps/s on one core (8 minutes); the default variant keeps using pybullet.

It is the sequential `run_trial(case, "spge", "paper", ...)` step for step, on the same random
streams (test/test_paper_batched_cartpole_and_phase_rule.py runs both and compares theta):
- the learner is core.spge.SPGE itself: SPGE.rollout_plan() gives the mixtures of the estimate's
  rollouts, the rollouts' rewards are fed to SPGE.observe in rollout order, as the sequential
  driver feeds them, and SPGE does GradEst and the step;
- the controller draws: rollout r of the run uses draws r (lt + 1) .. r (lt + 1) + lt of the
  stream of seed + 7 (rollout.UniformStream with block lt + 1), and starts from
  CartpoleEnv.reset(seed=envs.episode_seed(seed, r));
- the dynamics: the URDF's cart and pole as a 2-DOF rigid body (mass matrix from the cart mass,
  pole mass, COM distance l and pole inertia that pybullet reports), integrated with pybullet's
  semi-implicit Euler at dt / substeps with the force held over dt (equal to CartpoleEnv within
  ~1e-12 per step); reward, fall test and fall penalty of CartpoleEnv.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from improper_ros.core.mixture import softmax
from improper_ros.core.spge import SPGE, SPGEConfig
from improper_ros.envs.controlled import episode_seed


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
    if config.rollout_length + 1 > env.config.max_steps:
        raise ValueError("rollouts longer than the episode cap are not modelled")
    sim = BatchedCartpole(env)
    k = np.stack(gains)
    learner = SPGE(config, len(gains), seed=seed)
    draws = np.random.default_rng(seed + 7)  # the sequential run's controller draws, one block per rollout
    block, r = config.rollout_length + 1, env.config.initial_range
    zero = np.zeros(4)
    episode, steps = 0, 0
    update_steps, thetas = [0], [learner.theta]
    while steps < budget:
        probs = np.stack(learner.rollout_plan())
        n = len(probs)
        uniforms = draws.random(n * block).reshape(n, block)
        states = np.stack([np.random.default_rng(episode_seed(seed, episode + i)).uniform(-r, r, size=4)
                           for i in range(n)])
        episode += n
        rewards = np.zeros((n, block))
        lengths = np.full(n, block)
        alive = np.ones(n, dtype=bool)
        for t in range(block):
            chosen = sample_batch(probs, uniforms[:, t])
            forces = -np.einsum("ni,ni->n", k[chosen], states)
            states, step_rewards, fell = sim.step(states, forces)
            rewards[:, t] = np.where(alive, step_rewards, 0.0)
            lengths[alive & fell] = t + 1
            alive &= ~fell
            if not alive.any():
                break
        for i in range(n):  # in rollout order, as the sequential driver feeds them
            for t in range(lengths[i]):
                learner.observe(zero, 0, rewards[i, t], zero, None, done=bool(not alive[i] and t == lengths[i] - 1))
        steps += int(lengths.sum())
        update_steps.append(steps)
        thetas.append(learner.theta)
    # the mixture at checkpoint c is the one after the last update completed by step c (as in run_trial)
    checkpoints = list(range(0, budget + 1, record_every))
    index = np.searchsorted(np.asarray(update_steps), checkpoints, side="right") - 1
    mixtures = np.stack([softmax(thetas[i]) for i in index])
    return checkpoints, mixtures, steps
