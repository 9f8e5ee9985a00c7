"""The generality suite's tasks: each an environment, two or three imperfect base policies picked by a rule,
a learning budget and the judge every policy of the task is scored by.

Rules for the base policies (pick_controllers):
- robot_<course>: experiments/robot/follower_rule.py (short lookahead, long lookahead, careful);
- the gymnasium tasks: families.py (bang-bang on a velocity, the thresholds bracketing the best one);
- two_queue: the paper's {serve:0, serve:1} at (0.4, 0.4) (Fig. 3(a)); each alone is unstable;
- path_graph: the paper's 4-queue path graph served by its three maximal independent sets {0, 2},
  {1, 3}, {0, 3} as fixed schedules (the paper's MaxWeight and MER are left out: MER alone is the
  best there, a corner). Rates 0.45, not the paper's 0.495: there the only stable mixtures lie within
  0.005 of (0.5, 0.5, 0) and the queues take ~1e5 slots to settle, too slow for a 10-seed suite;
- chain: the paper's K1, K2 (appendix);
- cartpole: the paper's K_opt + Delta and K_opt - Delta at the cartpole table's paper point (Fig. 2(b)).

Starts (start): "uniform" (the robot: as the mixer starts, theta_init unset), or "far": of the
mixtures with 0.8 on one base policy and the rest shared evenly, the one farthest (max-norm) from
the best fixed mixture (a start at least 0.2 from where learning should end, as the project's
convergence rule asks).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from typing import Any

import gymnasium

from improper_ros.api.controlled import PoliciesOnEnv
from improper_ros.core.rollout import ControlledEnv
from improper_ros.envs.controlled import CartpoleControlledEnv, ChainEnv, QueueEnv
from improper_ros.envs.diffdrive import DiffDriveConfig
from improper_ros.envs.diffdrive_mixing import MixedFollowersEnv
from improper_ros.envs.queues import PATH4_SCHEDULES, TWO_QUEUE_SCHEDULES, QueueNetworkConfig
from improper_ros.experiments.generality.families import FAMILIES, pick_thresholds
from improper_ros.experiments.generality.judges import Episodes, Judge, Window
from improper_ros.experiments.paper.baselines import CHAIN_DISCOUNT
from improper_ros.experiments.robot.follower_rule import pick_followers, specs_from
from improper_ros.experiments.robot.steady_state import LapWindow
from improper_ros.gym.controlled import ControlledGymEnv

CHECKPOINTS = (1 / 16, 1 / 8, 1 / 4, 1 / 2, 3 / 4, 1.0)  # of the budget: where a learner's policy is judged


@dataclass(frozen=True)
class SuiteTask:
    name: str
    title: str
    kind: str  # robot, gym, queue, chain, cartpole
    budget: int  # learning steps (ticks) per seed
    judge: Judge
    grid_step: float  # of the simplex grid of fixed mixtures
    start: str = "far"  # or "uniform"
    resets: bool = True  # the learner's restarts are honoured (a simulator); the robot runs on, as the mixer does
    deterministic: bool = False  # nothing but the controller draws is random: a base policy alone is judged once
    state_scale: float = 1.0  # a contextual policy's policy_feature_scale unless the learner sets one
    episode_limit: int | None = None  # PPO's time limit on a continuing task (it bootstraps through it)
    checkpoints: tuple[float, ...] = CHECKPOINTS
    params: dict[str, Any] = field(default_factory=dict)

    def checkpoint_steps(self) -> list[int]:
        return sorted({max(1, round(self.budget * fraction)) for fraction in self.checkpoints})


ROBOT_CHECKPOINTS = (1 / 8, 1 / 4, 1 / 2, 1.0)  # a judged window costs ~2,000 ticks of pybullet


def _robot(course: str, course_file: str = "") -> SuiteTask:
    return SuiteTask(f"robot_{course}", f"robot twin, {course}", "robot", 20_000, LapWindow(), 0.25, start="uniform",
                     resets=False, deterministic=True, episode_limit=1_000, checkpoints=ROBOT_CHECKPOINTS,
                     params={"course": course, "course_file": course_file})


def robot_task_on_file(name: str, course_file: str) -> SuiteTask:
    """The robot task on a course of one's own (envs/course_file.py), named `name` (the file's course name)."""
    return _robot(name, course_file)


def _gym(name: str, env_id: str) -> SuiteTask:
    return SuiteTask(name, f"gymnasium {env_id}", "gym", 50_000, Episodes(30), 0.1, params={"env_id": env_id})


TASKS: dict[str, SuiteTask] = {task.name: task for task in (
    _robot("chicane"),
    _robot("rounded_rectangle"),
    _gym("acrobot", "Acrobot-v1"),
    _gym("mountain_car", "MountainCar-v0"),
    _gym("mountain_car_continuous", "MountainCarContinuous-v0"),
    SuiteTask("two_queue", "two queues (0.4, 0.4), {serve:0, serve:1}", "queue", 20_000, Window(5_000, 20_000), 0.1,
              state_scale=5.0, episode_limit=1_000,
              params={"rates": (0.4, 0.4), "network": "two_queue", "controllers": ("serve:0", "serve:1")}),
    SuiteTask("path_graph", "4-queue path graph (0.45 each), {0,2} {1,3} {0,3}", "queue", 50_000,
              Window(10_000, 40_000), 0.25, state_scale=10.0, episode_limit=1_000,
              params={"rates": (0.45,) * 4, "network": "path4",
                      "controllers": ("serve:0+2", "serve:1+3", "serve:0+3")}),
    SuiteTask("chain", "chain MDP {K1, K2}", "chain", 50_000, Episodes(200, CHAIN_DISCOUNT), 0.1,
              params={"controllers": ("K1", "K2")}),
    SuiteTask("cartpole", "pybullet cartpole {K_opt+Delta, K_opt-Delta}", "cartpole", 50_000, Episodes(10), 0.1,
              params={"controllers": ("K_opt+Delta", "K_opt-Delta")}),
)}


def suite_task(name: str, scale: float = 1.0) -> SuiteTask:
    """TASKS[name] with its budget and judge window scaled (scale < 1: a quick look or a test, not a result).

    The robot's window stays whole laps: only its budget scales.
    """
    task = TASKS[name]
    if scale == 1.0:
        return task
    judge = task.judge
    if isinstance(judge, Window):
        judge = Window(max(1, round(judge.warmup * scale)), max(10, round(judge.window * scale)))
    elif isinstance(judge, Episodes):
        judge = Episodes(max(2, round(judge.count * scale)), judge.discount)
    return replace(task, budget=max(16, round(task.budget * scale)), judge=judge)


def select_tasks(names: list[str] | None) -> list[SuiteTask]:
    if not names:
        return list(TASKS.values())
    unknown = [name for name in names if name not in TASKS]
    if unknown:
        raise ValueError(f"unknown task(s) {', '.join(unknown)}; expected some of {', '.join(TASKS)}")
    return [TASKS[name] for name in names]


def pick_controllers(task: SuiteTask) -> dict[str, Any]:
    """The rule's base policies: {"controllers": what make_env needs, "labels": names, "rule": what it read}."""
    if task.kind == "robot":
        picked = pick_followers(task.params["course"], course_file=task.params.get("course_file", ""))
        return {"controllers": picked["followers"], "labels": [f["name"] for f in picked["followers"]],
                "rule": {k: v for k, v in picked.items() if k != "ladders"}}
    if task.kind == "gym":
        picked = pick_thresholds(task.params["env_id"])
        return {"controllers": picked["thresholds"], "labels": [f"c = {c:g}" for c in picked["thresholds"]],
                "rule": picked}
    names = list(task.params["controllers"])
    return {"controllers": names, "labels": names, "rule": {"rule": "the paper's controllers"}}


@contextlib.contextmanager
def opened(task: SuiteTask, controllers: list[Any], seed: int) -> Iterator[ControlledEnv]:
    """The task's environment with its base controllers inside, built on `seed`, closed afterwards."""
    if task.kind == "robot":
        config = DiffDriveConfig(course=task.params["course"], course_file=task.params.get("course_file", ""))
        env = MixedFollowersEnv(specs_from({"followers": controllers}), config)
        close = env.close
    elif task.kind == "gym":
        family = FAMILIES[task.params["env_id"]]
        gym_env = gymnasium.make(family.env_id)
        env, close = PoliciesOnEnv(gym_env, [family.policy(c) for c in controllers], seed), gym_env.close
    elif task.kind == "queue":
        schedules = PATH4_SCHEDULES if task.params["network"] == "path4" else TWO_QUEUE_SCHEDULES
        env = QueueEnv(QueueNetworkConfig(rates=tuple(task.params["rates"]), schedules=schedules), controllers, seed)
        close = None
    elif task.kind == "chain":
        env, close = ChainEnv(seed), None
    else:
        from improper_ros.experiments.paper.trial_tasks import cartpole  # one pybullet cartpole per process

        gains, simulator = cartpole()
        env, close = CartpoleControlledEnv([gains[name] for name in controllers], simulator, seed), None
    try:
        yield env
    finally:
        if close is not None:
            close()


@contextlib.contextmanager
def opened_gym(task: SuiteTask, controllers: list[Any], seed: int) -> Iterator[gymnasium.Env]:
    """The same task as a gymnasium env with a Discrete(M) action over its base policies (for PPO)."""
    if task.kind == "gym":
        from improper_ros.gym import ImproperEnv

        family = FAMILIES[task.params["env_id"]]
        env = ImproperEnv(gymnasium.make(family.env_id), [family.policy(c) for c in controllers])
        try:
            yield env
        finally:
            env.close()
        return
    with opened(task, controllers, seed) as inner:
        env: gymnasium.Env = ControlledGymEnv(inner, len(controllers))
        if task.episode_limit is not None:
            env = gymnasium.wrappers.TimeLimit(env, task.episode_limit)
        yield env
