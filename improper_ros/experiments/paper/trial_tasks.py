"""The paper's trials as trial-engine tasks (experiments.trials.tasks): what a worker runs, and how.

A worker builds the pybullet cartpole and the paper point's gains once per process (cartpole()),
so a cartpole trial's result depends on its task alone.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from improper_ros.experiments.paper.cases import PaperCase
from improper_ros.experiments.paper.runner import Trial, initial_theta, run_trial
from improper_ros.experiments.trials.tasks import Task, call

TRIAL = "improper_ros.experiments.paper.runner:Trial"


def trial(case: PaperCase, algorithm: str, variant: str, steps: int, seed: int,
          schedule_steps: int | None = None, settings: dict[str, Any] | None = None) -> Task:
    """A learner trial (runner.run_trial) of `case`."""
    return call("improper_ros.experiments.paper.trial_tasks:run_trial_task",
                name=_name(case, algorithm, variant, seed), result=TRIAL, case=case, algorithm=algorithm,
                variant=variant, steps=steps, seed=seed, schedule_steps=schedule_steps,
                settings=tuple(sorted((settings or {}).items())))


def paper(case: PaperCase, steps: int, seed: int) -> Task:
    """A paper-variant trial (pipeline.paper_trial) of a stationary case."""
    return call("improper_ros.experiments.paper.trial_tasks:run_paper_task",
                name=_name(case, case.family, "paper", seed), result=TRIAL, case=case, steps=steps, seed=seed)


def _name(case: PaperCase, algorithm: str, variant: str, seed: int) -> str:
    return f"{case.name}/{algorithm}/{variant}/seed {seed}"


@functools.lru_cache(maxsize=1)
def cartpole() -> tuple[dict[str, np.ndarray], Any]:
    """Gains of Fig. 2(a)/(b) (the cartpole table's Delta at the paper's operating point) and the
    pybullet cartpole, built once per worker process."""
    from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv
    from improper_ros.experiments.paper.cartpole_operating_points import PAPER_DELTA
    from improper_ros.experiments.paper.cartpole_table import design_gains

    env = CartpoleEnv(CartpoleConfig())
    gains = design_gains(env, PAPER_DELTA)
    return {"K_opt": gains["K_opt"], "K_opt+Delta": gains["K1"], "K_opt-Delta": gains["K2"]}, env


def run_trial_task(case: PaperCase, algorithm: str, variant: str, steps: int, seed: int,
                   schedule_steps: int | None, settings: tuple[tuple[str, Any], ...]) -> Trial:
    return run_trial(case, algorithm, variant, steps, seed, schedule_steps=schedule_steps,
                     cartpole=cartpole() if case.env == "cartpole" else None, settings=dict(settings))


def run_paper_task(case: PaperCase, steps: int, seed: int) -> Trial:
    return paper_trial(case, steps, seed, cartpole() if case.env == "cartpole" else None)


def paper_trial(case: PaperCase, steps: int, seed: int, cartpole: Any | None) -> Trial:
    """One paper-variant trial of a stationary case for `steps` steps (batched physics for the cartpole)."""
    if case.env == "cartpole":
        from improper_ros.core.spge import SPGEConfig
        from improper_ros.experiments.paper.batched import spge_cartpole_trial

        gains, env = cartpole
        config = SPGEConfig(theta_init=initial_theta(case, seed), gradient_norm=10.0)  # as make_learner's paper
        checkpoints, mixtures, _ = spge_cartpole_trial(config, [gains[n] for n in case.controllers], env, steps,
                                                       seed, case.record_every)
        return Trial(seed, checkpoints, mixtures, np.empty(0), 0)
    return run_trial(case, case.family, "paper", steps, seed)
