"""`improper-ros experiment queue`: seeds of in-process runs, summarised as JSON.

For two controllers the JSON also names the best fixed mixture: exactly, from
the mean backlog of a two-queue system served at rates mu = (p, 1-p),
sum_i l_i (1 - l_i) / (mu_i - l_i), when the controllers are serve:0 and
serve:1; otherwise by long-run simulation on a grid of p.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from improper_ros.core.baselines import FixedMixture
from improper_ros.core.learners import make_learner
from improper_ros.core.rollout import Rollout
from improper_ros.envs.queues import NETWORKS, QueueNetworkConfig, RatePhase
from improper_ros.evaluate.convergence import enter_and_hold
from improper_ros.experiments.paper.queue_run import run_queue


@dataclass
class QueueExperiment:
    rates: Sequence[float]
    controllers: Sequence[str]
    algorithm: str = "nac"
    steps: int = 20_000
    seeds: int = 10
    network: str = "two_queue"
    buffer: int = 1000
    theta_init: Sequence[float] | None = None
    switch_at: int | None = None
    rates_after: Sequence[float] | None = None
    tie_break: str = "random"
    settings: dict[str, Any] = field(default_factory=dict)  # learner parameters

    def network_config(self) -> QueueNetworkConfig:
        changes = ()
        if self.switch_at is not None:
            if self.rates_after is None:
                raise ValueError("--switch-at needs --rates-after")
            changes = (RatePhase(self.switch_at, tuple(self.rates_after)),)
        if self.network not in NETWORKS:
            raise ValueError(f"unknown network {self.network!r}; expected one of {', '.join(NETWORKS)}")
        return QueueNetworkConfig(
            rates=tuple(self.rates), schedules=NETWORKS[self.network], buffer=self.buffer,
            rate_changes=changes,
        )


def exact_two_queue_backlog(rates: Sequence[float], p: float) -> float:
    """Mean backlog of two queues served w.p. (p, 1-p); inf where unstable."""
    mu = np.array([p, 1.0 - p])
    lam = np.asarray(rates, dtype=float)
    if np.any(mu <= lam):
        return float("inf")
    return float(np.sum(lam * (1 - lam) / (mu - lam)))


def best_fixed_two_queue(rates: Sequence[float]) -> float | None:
    """argmin_p of exact_two_queue_backlog, or None if no p stabilises both queues."""
    low, high = rates[0], 1.0 - rates[1]
    if low >= high:
        return None
    result = minimize_scalar(
        lambda p: exact_two_queue_backlog(rates, p), bounds=(low + 1e-9, high - 1e-9),
        method="bounded", options={"xatol": 1e-6},
    )
    return float(result.x)


def simulated_backlog(
    network: QueueNetworkConfig, controllers: Sequence[str], probs: Sequence[float],
    steps: int, seeds: int, tie_break: str = "random",
) -> float:
    """Long-run mean backlog of a fixed mixture (second half of each run, mean over seeds)."""
    values = []
    for seed in range(seeds):
        run = run_queue(
            network, controllers, lambda m, d: FixedMixture(probs, m), steps,
            seed=10_000 + seed, tie_break=tie_break,
        )
        values.append(run.costs[steps // 2:].mean())
    return float(np.mean(values))


def best_fixed_mixture(
    network: QueueNetworkConfig, controllers: Sequence[str], tie_break: str = "random",
) -> float:
    """Probability of the first of two controllers in the best fixed mixture."""
    if tuple(controllers) == ("serve:0", "serve:1") and len(network.rates) == 2:
        exact = best_fixed_two_queue(network.rates)
        if exact is not None:
            return exact
    grid = np.linspace(0.0, 1.0, 21)
    backlog = [simulated_backlog(network, controllers, [p, 1 - p], 20_000, 2, tie_break) for p in grid]
    return float(grid[int(np.argmin(backlog))])


def steps_to_band(result: Rollout, target: float, index: int = 0, after: int = 0, end: int | None = None) -> int | None:
    """Steps after `after` until pi[index] enters the 0.05 band around target and holds it to `end`
    (None: the end of the run)."""
    probabilities = np.asarray(result.probabilities)[:, [index]]
    return enter_and_hold(result.steps, probabilities, [target], start=after, end=end).hit


def run_experiment(
    experiment: QueueExperiment, progress: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """All seeds; the JSON-ready summary described in the module docstring."""
    network = experiment.network_config()
    settings = dict(experiment.settings)
    if experiment.theta_init is not None:
        settings["theta_init"] = list(experiment.theta_init)
    two = len(experiment.controllers) == 2
    best = best_fixed_mixture(network, experiment.controllers, experiment.tie_break) if two else None
    best_after = None
    if two and experiment.switch_at is not None:
        after = QueueNetworkConfig(rates=tuple(experiment.rates_after), schedules=network.schedules,
                                   buffer=network.buffer)
        best_after = best_fixed_mixture(after, experiment.controllers, experiment.tie_break)
    runs = []
    for seed in range(experiment.seeds):
        result = run_queue(
            network, experiment.controllers,
            lambda m, d: make_learner(experiment.algorithm, m, d, settings),
            experiment.steps, seed, tie_break=experiment.tie_break, progress=progress,
        )
        tail = result.costs[-max(1, experiment.steps // 5):]
        run: dict[str, Any] = {
            "seed": seed,
            "steps": result.steps,
            "probabilities": result.probabilities.tolist(),
            "final_probabilities": result.probabilities[-1].tolist(),
            "mean_backlog": float(tail.mean()),
        }
        if best is not None:
            run["best_fixed"] = [best, 1 - best]
            run["steps_to_band"] = steps_to_band(result, best, end=experiment.switch_at)
        if best_after is not None:
            run["best_fixed_after_switch"] = [best_after, 1 - best_after]
            run["steps_to_band_after_switch"] = steps_to_band(result, best_after, after=experiment.switch_at)
        runs.append(run)
    return {
        "rates": list(experiment.rates),
        "controllers": list(experiment.controllers),
        "algorithm": experiment.algorithm,
        "settings": settings,
        "runs": runs,
    }
