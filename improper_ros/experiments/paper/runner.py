"""One trial of a paper case: environment + base controllers + a mixture learner, via run_rollout.

The loop is the paper's: draw m_t ~ pi_t, apply K_{m_t}, feed (s, m, r, s') to the learner.
Episodic environments (chain, cartpole) restart at s_0 ~ rho when an episode ends; restarts the
learner asks for are honoured (SPGE: every rollout from s_0 ~ mu; ACIL's paper variant: the
actor's s' ~ P_bar), queues included. SPGE's controller draws are aligned to one block of
lt + 1 per rollout (rollout.UniformStream), so the batched cartpole runner replays them exactly.
The recorded mixture is pi_theta = softmax(theta) (for SPGE without the perturbation).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from improper_ros.core.learner import Learner
from improper_ros.core.learners import make_learner as make_named_learner
from improper_ros.core.rollout import ControlledEnv, UniformStream, run_rollout
from improper_ros.core.spge import PAPER_CARTPOLE_GRADIENT_NORM, SPGE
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

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Plain arrays, for the trial cache (experiments.trials.cache)."""
        return {"seed": np.array(self.seed), "steps": np.asarray(self.steps, dtype=np.int64),
                "probabilities": np.asarray(self.probabilities, dtype=float),
                "costs": np.asarray(self.costs, dtype=float), "episodes": np.array(self.episodes)}

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> Trial:
        """The trial to_arrays() wrote; ValueError for anything else."""
        if set(arrays) != {"seed", "steps", "probabilities", "costs", "episodes"}:
            raise ValueError(f"arrays {sorted(arrays)} are not a trial's")
        steps, probabilities, costs = arrays["steps"], arrays["probabilities"], arrays["costs"]
        if steps.ndim != 1 or steps.dtype.kind != "i" or probabilities.ndim != 2 or len(probabilities) != len(steps):
            raise ValueError("checkpoints and probabilities do not match")
        if costs.ndim != 1 or not np.all(np.isfinite(probabilities)):
            raise ValueError("costs or probabilities are malformed")
        return cls(int(arrays["seed"]), [int(s) for s in steps], probabilities.astype(float), costs.astype(float),
                   int(arrays["episodes"]))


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


def learner_settings(algorithm: str, variant: str, case: PaperCase, seed: int) -> dict[str, Any]:
    """The flat settings core.learners.make_learner takes, for a case, a variant and a seed."""
    settings: dict[str, Any] = {"theta_init": initial_theta(case, seed), "seed": seed}
    if algorithm in ("nac", "ac", "spge"):  # the learners with a paper variant
        settings["variant"] = "paper" if variant == "paper" else "robust"
    if algorithm == "spge" and variant == "paper":
        # the paper rescales GradValue to norm 10 in the cartpole runs only
        settings["spge_gradient_norm"] = PAPER_CARTPOLE_GRADIENT_NORM if case.env == "cartpole" else None
    if variant == "default":
        # a case may tune its default variant (documented in the case's notes)
        settings.update(case.extra.get("acil", {}) if algorithm in ("nac", "ac") else {})
        settings.update({f"spge_{k}": v for k, v in case.extra.get("spge", {}).items()} if algorithm == "spge" else {})
    return settings


def make_learner(algorithm: str, variant: str, case: PaperCase, seed: int, state_dim: int,
                 overrides: Mapping[str, Any] | None = None) -> Learner:
    """nac / ac (ACIL), spge, exp3, or fixed:<p0>,<p1>,...; variant default (robust) | paper.

    `overrides`: learner settings (core.learners.make_learner's names) on top of the case's, e.g. a sweep's.
    """
    m = len(case.controllers)
    if algorithm.startswith("fixed:"):
        probabilities = [float(p) for p in algorithm.removeprefix("fixed:").split(",")]
        return make_named_learner("fixed", m, state_dim, {"fixed_probabilities": probabilities})
    return make_named_learner(algorithm, m, state_dim,
                              {**learner_settings(algorithm, variant, case, seed), **(overrides or {})})


def common_random_numbers(learner: SPGE) -> Callable[[ControlledEnv, UniformStream], None]:
    """on_episode hook: every -u rollout group replays the arrivals and controller draws of its +u group.

    So mr(+u) - mr(-u) measures the two mixtures' difference rather than arrival noise
    (a case's extra["crn"], default variant, antithetic SPGE; the paper draws them independently).
    """
    group: dict[str, Any] = {}

    def rewind(env: Any, uniforms: UniformStream) -> None:
        if learner.state.rollout != 0:
            return
        if learner.state.sign == 1:
            group["start"] = (env.snapshot(), uniforms.position)
        else:
            env.restore(group["start"][0])
            uniforms.position = group["start"][1]
    return rewind


def run_trial(
    case: PaperCase,
    algorithm: str,
    variant: str,
    steps: int,
    seed: int,
    schedule_steps: int | None = None,
    cartpole: Any | None = None,
    progress: Callable[[int], None] | None = None,
    settings: Mapping[str, Any] | None = None,
) -> Trial:
    """`steps` environment steps; rate switches are placed for a run of schedule_steps (default steps).

    `settings`: learner settings on top of the case's (make_learner's overrides)."""
    env = make_env(case, schedule_steps or steps, seed, cartpole)
    learner = make_learner(algorithm, variant, case, seed, env.state_dim, settings)
    spge = isinstance(learner, SPGE)
    crn = spge and variant == "default" and bool(case.extra.get("crn")) and learner.config.antithetic
    rollout = run_rollout(
        env, learner, UniformStream(seed + 7, block=learner.config.rollout_length + 1 if spge else None),
        steps=steps, restarts=np.random.default_rng(seed + 13), record_every=case.record_every,
        on_episode=common_random_numbers(learner) if crn else None, progress=progress,
    )
    return Trial(seed, rollout.steps, rollout.probabilities, rollout.costs, 1 + rollout.episodes + rollout.restarts)
