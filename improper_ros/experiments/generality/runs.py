"""What a worker of the trial engine runs for the suite: the rule, one judged fixed mixture, one learner run.

Every function takes plain arguments (a task's name, the rule's controllers, seeds) and returns
JSON, so the engine can key, cache and ship it. A learning run uses seed s for its environment,
its controller draws and its restarts; every judgement of it (the start, each checkpoint) uses the
judging seed EVAL_OFFSET + s, the seed on which the fixed mixtures of seed s are judged too.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import numpy as np

from improper_ros.core.learner import Learner
from improper_ros.core.rollout import UniformStream, run_rollout
from improper_ros.experiments.generality.judges import judge_policy
from improper_ros.experiments.generality.learner_specs import build_learner
from improper_ros.experiments.generality.tasks import SuiteTask, opened, pick_controllers, suite_task
from improper_ros.experiments.trials.tasks import Task, call

EVAL_OFFSET = 1_000
_HERE = "improper_ros.experiments.generality.runs"


def rule_task(task: str) -> Task:
    return call(f"{_HERE}:run_rule", name=f"{task}/rule", task=task)


def fixed_task(task: str, scale: float, controllers: list[Any], probabilities: Sequence[float], seed: int) -> Task:
    return call(f"{_HERE}:run_fixed", name=f"{task}/fixed/seed {seed}", task=task, scale=scale,
                controllers=controllers, probabilities=[float(p) for p in probabilities], seed=seed)


def learner_task(task: str, scale: float, controllers: list[Any], settings: dict[str, Any],
                 start: list[float] | None, seed: int, label: str) -> Task:
    return call(f"{_HERE}:run_learner", name=f"{task}/{label}/seed {seed}", task=task, scale=scale,
                controllers=controllers, settings=settings, start=start, seed=seed)


def run_rule(task: str) -> dict[str, Any]:
    return pick_controllers(suite_task(task))


def judge_on(task: SuiteTask, controllers: list[Any], policy: Any, seed: int) -> dict[str, Any]:
    """`policy` judged on the task's judging seed for `seed`."""
    with opened(task, controllers, EVAL_OFFSET + seed) as env:
        return judge_policy(task.judge, env, policy, len(controllers), EVAL_OFFSET + seed)


def run_fixed(task: str, scale: float, controllers: list[Any], probabilities: list[float], seed: int) -> dict[str, Any]:
    probs = np.asarray(probabilities, dtype=float)
    return judge_on(suite_task(task, scale), controllers, lambda state: probs, seed)


class Checkpointing:
    """A learner that keeps a copy of itself after each of the given numbers of observed transitions."""

    def __init__(self, learner: Learner, at: Sequence[int]) -> None:
        self._learner = learner
        self._at = set(at)
        self._seen = 0
        self.copies: dict[int, Learner] = {0: copy.deepcopy(learner)}

    def __getattr__(self, name: str) -> Any:
        return getattr(self._learner, name)

    def observe(self, *args: Any, **kwargs: Any) -> None:
        self._learner.observe(*args, **kwargs)
        self._seen += 1
        if self._seen in self._at:
            self.copies[self._seen] = copy.deepcopy(self._learner)


def run_learner(task: str, scale: float, controllers: list[Any], settings: dict[str, Any],
                start: list[float] | None, seed: int) -> dict[str, Any]:
    """Learn for the task's budget from `start`; judge the learner's answer (output_probabilities) at every checkpoint.

    Checkpoint 0 is the start. The learner's answer may look at the state (a contextual mixture).
    """
    suite = suite_task(task, scale)
    with opened(suite, controllers, seed) as env:
        learner = build_learner(settings, len(controllers), env.state_dim, seed, start, suite.state_scale,
                                task=env)
        watched = Checkpointing(learner, suite.checkpoint_steps())
        run_rollout(env, watched, UniformStream(seed), steps=suite.budget,
                    restarts=np.random.default_rng(seed + 13) if suite.resets else None, record_every=suite.budget)
    steps = sorted(watched.copies)
    results = [judge_on(suite, controllers, watched.copies[t].output_probabilities, seed) for t in steps]
    return {"steps": steps, "results": results, "learner": type(learner).__name__,
            "probabilities": [watched.copies[t].output_probabilities().tolist() for t in steps]}
