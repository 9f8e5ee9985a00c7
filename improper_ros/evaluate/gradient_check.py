"""The gradient check: does a learner's update point where the task's metric improves?

For a learner, an environment (a factory of seeded ControlledEnvs) and a mixture pi_0 = softmax(theta_0):

- the learner's mean update with theta frozen: the learner runs on the environment from theta_0 for
  `ticks` steps; every time it updates theta (ACIL's actor step, SPGE's step after an estimate, a
  block learner's step after its blocks) the update Delta = theta_new - theta_0 is recorded and theta
  is put back to theta_0 (through its state_dict, so the critic, the batches in progress and the
  add-ons' state go on as they are). The mean of the Deltas is the direction the learner's estimator
  points to at pi_0, its step-size schedules (Kesten gains, trust region) included: what it would do;
- the true direction: the gradient of the task's metric J(theta) (by default the mean reward per
  step after `warmup` steps) by central finite differences, dJ/dtheta_i ~ (J(theta_0 + h e_i) -
  J(theta_0 - h e_i)) / 2h, each J from a fixed mixture held for `fd_ticks` steps. All 2M runs of
  a seed use that seed's environment and the same controller draws (common random numbers), so
  their difference is the mixtures' and not the draws';
- their cosine, per seed and of the seed means, with standard errors over the seeds.

softmax(theta + c 1) = softmax(theta): only the part of a direction orthogonal to (1, ..., 1) changes
the mixture, so both directions are projected onto that subspace before any cosine. For a NAC
learner the update is a natural-gradient step, F^-1 g: at the uniform mixture F is a multiple of
the identity on that subspace and the two agree; elsewhere `natural_cosine` compares the update with
F^+ g, the natural direction of the finite differences.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from improper_ros.api.learn import make_learner
from improper_ros.core.baselines import FixedMixture, check_probabilities
from improper_ros.core.learner import Learner
from improper_ros.core.mixture import fisher_information, softmax
from improper_ros.core.rollout import ControlledEnv, Rollout, UniformStream, run_rollout

EnvFactory = Callable[[int], ControlledEnv]
Metric = Callable[[Rollout], float]
UPDATE_COUNTERS = ("actor_updates", "updates")  # the stats() key of each learner's update count
DRAWS_OFFSET = 1_000  # the controller draws of seed s come from UniformStream(s + DRAWS_OFFSET)


def mean_reward_after(warmup: int) -> Metric:
    """The metric J: the mean reward per step after the first `warmup` steps (steady state)."""
    def metric(rollout: Rollout) -> float:
        costs = rollout.costs[warmup:]
        if costs.size == 0:
            raise ValueError(f"the run has no steps after its warm-up of {warmup}")
        return -float(np.mean(costs))
    return metric


def centred(vector: np.ndarray) -> np.ndarray:
    """The part of a theta-direction that changes the mixture (orthogonal to (1, ..., 1))."""
    vector = np.asarray(vector, dtype=float)
    return vector - vector.mean(axis=-1, keepdims=True)


def cosine(a: np.ndarray, b: np.ndarray) -> float:
    """cos(a, b) of the centred directions; nan when either is zero."""
    a, b = centred(a), centred(b)
    norms = np.linalg.norm(a) * np.linalg.norm(b)
    return float(a @ b / norms) if norms > 0 else float("nan")


@dataclass
class FrozenUpdates:
    """The learner's updates at theta_0 (one row per update) and its steps."""

    updates: np.ndarray  # updates x M
    steps: int

    @property
    def mean(self) -> np.ndarray:
        return self.updates.mean(axis=0) if len(self.updates) else np.zeros(self.updates.shape[1])


class _Frozen:
    """A learner whose theta is put back to theta_0 after every update it makes (the Deltas are kept)."""

    def __init__(self, learner: Learner, theta0: np.ndarray) -> None:
        self.learner = learner
        self.theta0 = theta0
        self.updates: list[np.ndarray] = []
        stats = learner.stats()
        self._counter = next((key for key in UPDATE_COUNTERS if key in stats), None)
        self._count = stats.get(self._counter, 0.0) if self._counter else 0.0

    @property
    def theta(self) -> np.ndarray:
        return self.learner.theta

    def probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        return self.learner.probabilities(state)

    def restart_probability(self) -> float:
        return self.learner.restart_probability()

    def observe(self, *args: Any, **kwargs: Any) -> None:
        self.learner.observe(*args, **kwargs)
        theta = self.learner.theta
        if self._counter is not None:
            count = self.learner.stats()[self._counter]
            updated, self._count = count > self._count, count
        else:
            updated = not np.array_equal(theta, self.theta0)
        if updated:
            self.updates.append(theta - self.theta0)
            state = self.learner.state_dict()
            state["theta"] = self.theta0.tolist()
            self.learner.load_state_dict(state)


def frozen_updates(learner: Learner, env: ControlledEnv, ticks: int, seed: int,
                   progress: Callable[[int], None] | None = None) -> FrozenUpdates:
    """Run `learner` (built at theta_0) on `env` for `ticks` steps with its theta frozen at theta_0."""
    if not any(key in learner.stats() for key in UPDATE_COUNTERS):
        raise ValueError(f"{type(learner).__name__} makes no update of theta to check (halving races fixed "
                         "mixtures: judge its winner with bench/robot_learner.py)")
    theta0 = np.asarray(learner.theta, dtype=float)
    frozen = _Frozen(learner, theta0)
    run_rollout(env, frozen, UniformStream(seed + DRAWS_OFFSET), steps=ticks, record_every=max(1, ticks // 100),
                progress=progress)
    updates = np.array(frozen.updates) if frozen.updates else np.zeros((0, theta0.size))
    return FrozenUpdates(updates, ticks)


def finite_difference(make_env: EnvFactory, theta0: np.ndarray, seed: int, step: float, ticks: int,
                      metric: Metric, progress: Callable[[int], None] | None = None) -> np.ndarray:
    """dJ/dtheta at theta_0 by central differences, every run on make_env(seed) with the same draws."""
    gradient = np.zeros(theta0.size)
    for i in range(theta0.size):
        values = []
        for sign in (1.0, -1.0):
            theta = theta0.copy()
            theta[i] += sign * step
            env = make_env(seed)
            try:
                rollout = run_rollout(env, FixedMixture(softmax(theta), theta.size), UniformStream(seed + DRAWS_OFFSET),
                                      steps=ticks, record_every=max(1, ticks // 100), progress=progress)
            finally:
                getattr(env, "close", lambda: None)()
            values.append(metric(rollout))
        gradient[i] = (values[0] - values[1]) / (2.0 * step)
    return gradient


@dataclass
class GradientCheck:
    """diagnose_gradient's answer; directions are in theta-space, centred (see the module's docstring)."""

    mixture: list[float]
    seeds: list[int]
    ticks: int
    fd_step: float
    fd_ticks: int
    updates: np.ndarray  # seeds x M: each seed's mean update
    update_counts: list[int]  # updates per seed
    finite_differences: np.ndarray  # seeds x M: each seed's dJ/dtheta
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def cosines(self) -> np.ndarray:
        """cos(mean update, finite differences) of each seed."""
        return np.array([cosine(u, g) for u, g in zip(self.updates, self.finite_differences, strict=True)])

    @property
    def cosine_of_means(self) -> float:
        """cos of the seed-mean update and the seed-mean finite differences."""
        return cosine(self.updates.mean(axis=0), self.finite_differences.mean(axis=0))

    @property
    def natural_cosine(self) -> float:
        """cos of the seed-mean update and F^+ (seed-mean finite differences), F = diag(pi) - pi pi^T."""
        natural = np.linalg.pinv(fisher_information(np.asarray(self.mixture))) @ self.finite_differences.mean(axis=0)
        return cosine(self.updates.mean(axis=0), natural)

    def as_dict(self) -> dict[str, Any]:
        def mean_and_se(rows: np.ndarray) -> tuple[list[float], list[float]]:
            rows = centred(rows)
            se = rows.std(axis=0, ddof=1) / np.sqrt(len(rows)) if len(rows) > 1 else np.full(rows.shape[1], np.nan)
            return rows.mean(axis=0).tolist(), se.tolist()

        update, update_se = mean_and_se(self.updates)
        fd, fd_se = mean_and_se(self.finite_differences)
        cosines = self.cosines
        return {
            "mixture": self.mixture, "seeds": self.seeds, "ticks": self.ticks, "fd_step": self.fd_step,
            "fd_ticks": self.fd_ticks, "update": update, "update_se": update_se, "update_counts": self.update_counts,
            "finite_difference": fd, "finite_difference_se": fd_se, "cosines": cosines.tolist(),
            "cosine_mean": float(np.nanmean(cosines)),
            "cosine_se": float(np.nanstd(cosines, ddof=1) / np.sqrt(len(cosines))) if len(cosines) > 1 else None,
            "cosine_of_means": self.cosine_of_means, "natural_cosine": self.natural_cosine, **self.extra,
        }


def diagnose_gradient(
    learner: str | Mapping[str, Any] | Callable[[np.ndarray, int], Learner],
    make_env: EnvFactory,
    mixture: Sequence[float],
    *,
    seeds: Sequence[int] = (0, 1),
    ticks: int = 20_000,
    fd_step: float = 0.5,
    fd_ticks: int = 3_600,
    warmup: int = 600,
    metric: Metric | None = None,
    progress: Callable[[int], None] | None = None,
    finite_differences: Sequence[Sequence[float]] | None = None,
) -> GradientCheck:
    """The learner's mean update at `mixture` with theta frozen, the metric's finite-difference gradient there,
    and their cosines (module docstring).

    learner: anything make_learner takes (its theta_init and seed are set here; built for the environment,
    so a mapping without an algorithm is auto's pick for it), or a function
    (theta_0, seed) -> Learner. make_env(seed): a fresh ControlledEnv; the same seed must give the same
    environment (its own random numbers included), which is what makes the differences common-random-number
    ones. metric: J of a fixed mixture's rollout, to be maximised (default: the mean reward after `warmup`
    steps). progress(steps): called as steps are done (2 M fd_ticks + ticks per seed). finite_differences:
    an earlier check's, one row per seed (GradientCheck.finite_differences), to compare another learner
    with the same estimate instead of running it again.
    """
    probabilities = np.asarray(mixture, dtype=float)
    check_probabilities(probabilities, probabilities.size)
    if np.any(probabilities <= 0.0):
        raise ValueError(f"the mixture must give every controller a positive probability, got {mixture!r}")
    if ticks < 1 or fd_ticks <= warmup or fd_step <= 0.0 or not seeds:
        raise ValueError("need ticks >= 1, fd_ticks > warmup, fd_step > 0 and at least one seed")
    theta0 = np.log(probabilities)
    given = None if finite_differences is None else [np.asarray(row, dtype=float) for row in finite_differences]
    if given is not None and (len(given) != len(seeds) or any(row.shape != theta0.shape for row in given)):
        raise ValueError(f"finite_differences must be {len(seeds)} rows of {theta0.size} numbers, one per seed")
    metric = metric or mean_reward_after(warmup)
    updates, counts, gradients = [], [], []
    for seed in seeds:
        env = make_env(seed)
        try:
            frozen = frozen_updates(_build(learner, theta0, env, seed), env, ticks, seed, progress)
        finally:
            getattr(env, "close", lambda: None)()
        updates.append(frozen.mean)
        counts.append(len(frozen.updates))
        if given is None:
            gradients.append(finite_difference(make_env, theta0, seed, fd_step, fd_ticks, metric, progress))
    return GradientCheck(probabilities.tolist(), list(seeds), ticks, fd_step, fd_ticks, np.array(updates), counts,
                         np.array(gradients if given is None else given))


def _build(learner: Any, theta0: np.ndarray, env: ControlledEnv, seed: int) -> Learner:
    if callable(learner):
        return learner(theta0, seed)
    if not isinstance(learner, (str, Mapping)):
        raise ValueError("learner must be an algorithm name, a settings mapping or a function (theta_0, seed) -> "
                         f"Learner, got {type(learner).__name__}")
    settings = {"algorithm": learner} if isinstance(learner, str) else dict(learner)
    settings["theta_init"] = theta0.tolist()
    settings["seed"] = seed
    return make_learner(settings, theta0.size, env.state_dim, task=env)  # no algorithm: auto's pick for env
