"""One trial of a paper case: environment + base controllers + a mixture learner.

The loop is the paper's: draw m_t ~ pi_t, apply K_{m_t}, feed (s, m, r, s')
to the learner. Episodic environments (chain, cartpole) restart at s_0 ~ mu
when an episode ends; SPGE also restarts the environment whenever it begins a
new rollout (GradEst draws every trajectory from s_0 ~ mu), queues included.
The recorded mixture is pi_theta itself (for SPGE without the perturbation).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.baselines import Exp3, FixedMixture
from improper_ros.core.learner import Learner
from improper_ros.core.mixture import sample
from improper_ros.core.spge import SPGE, SPGEConfig
from improper_ros.experiments.paper.cases import PaperCase
from improper_ros.experiments.paper.envs import make_env

VARIANTS = ("default", "paper")


@dataclass
class Trial:
    seed: int
    steps: list[int]  # checkpoints
    probabilities: np.ndarray  # checkpoints x M
    costs: np.ndarray  # -reward of every step
    episodes: int


def initial_theta(case: PaperCase, seed: int) -> list[float] | None:
    """log of the starting mixture (None: the paper's theta^1_m = 1)."""
    if case.random_start:
        # a random start away from the end state, so that reaching it means something
        rng = np.random.default_rng(seed + 555)
        p = rng.uniform(0.1, 0.3) if rng.random() < 0.5 else rng.uniform(0.7, 0.9)
        return [math.log(p), math.log(1 - p)]
    if case.start is None:
        return None
    return [math.log(p) for p in case.start]


def make_learner(algorithm: str, variant: str, case: PaperCase, seed: int, state_dim: int) -> Learner:
    """nac / ac (ACIL), spge, exp3, or fixed:<p0>,<p1>,...; variant default | paper."""
    theta = initial_theta(case, seed)
    m = len(case.controllers)
    if algorithm in ("nac", "ac"):
        config = ACILConfig.paper(algorithm=algorithm) if variant == "paper" else ACILConfig(algorithm=algorithm)
        config.theta_init = theta
        if variant == "default":
            for key, value in case.extra.get("acil", {}).items():
                setattr(config, key, value)
        return ACIL(config, m, state_dim)
    if algorithm == "spge":
        if variant == "paper":
            # the paper rescales GradValue to norm 10 in the cartpole runs only
            norm = 10.0 if case.env == "cartpole" else None
            return SPGE(SPGEConfig(theta_init=theta, gradient_norm=norm), m, seed=seed)
        # a case may tune SPGE's own settings for its default variant (documented in the case's notes)
        return SPGE(SPGEConfig.fast(theta_init=theta, **case.extra.get("spge", {})), m, seed=seed)
    if algorithm == "exp3":
        return Exp3(m)
    if algorithm.startswith("fixed:"):
        return FixedMixture([float(p) for p in algorithm.removeprefix("fixed:").split(",")], m)
    raise ValueError(f"unknown learner {algorithm!r}")


def mixture_of(learner: Learner) -> np.ndarray:
    return learner.mixture() if isinstance(learner, SPGE) else learner.probabilities()


def run_trial(
    case: PaperCase,
    algorithm: str,
    variant: str,
    steps: int,
    seed: int,
    schedule_steps: int | None = None,
    cartpole: Any | None = None,
    progress: Callable[[int], None] | None = None,
) -> Trial:
    """`steps` environment steps; rate switches are placed for a run of schedule_steps (default steps)."""
    env = make_env(case, schedule_steps or steps, seed, cartpole)
    learner = make_learner(algorithm, variant, case, seed, env.state_dim)
    spge = isinstance(learner, SPGE)
    uniforms = np.random.default_rng(seed + 7).random(steps)
    costs = np.empty(steps)
    checkpoints, history = [0], [mixture_of(learner).copy()]
    state = env.reset()
    episodes, fresh = 1, True
    every = case.record_every
    # common random numbers (a case's extra["crn"], default variant, antithetic SPGE): the -u rollouts of a
    # direction replay the arrivals and controller uniforms of its +u rollouts, so mr(+u) - mr(-u) measures
    # the mixtures' difference rather than arrival noise
    crn = spge and variant == "default" and bool(case.extra.get("crn")) and learner.config.antithetic
    cursor, group = 0, None  # next controller uniform; (env snapshot, cursor) at the +u group's start
    for t in range(steps):
        if spge and learner.needs_reset:
            if not fresh:
                state = env.reset()
                episodes += 1
            if crn and learner.state.rollout == 0:
                if learner.state.sign == 1:
                    group = (env.snapshot(), cursor)
                else:
                    env.restore(group[0])
                    cursor = group[1]
        probs = learner.probabilities()
        m = sample(probs, uniforms[cursor])
        cursor += 1
        reward, next_state, done = env.step(m)
        learner.observe(state, m, reward, next_state, probs, done)
        costs[t] = -reward
        fresh = False
        if done:
            state, fresh = env.reset(), True
            episodes += 1
        else:
            state = next_state
        if (t + 1) % every == 0:
            checkpoints.append(t + 1)
            history.append(mixture_of(learner).copy())
            if progress is not None:
                progress(every)
    if progress is not None:
        progress(steps % every)
    return Trial(seed, checkpoints, np.asarray(history), costs, episodes)
