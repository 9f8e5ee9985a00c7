"""The robot's shipped configurations, read for the in-process twin: course, followers and the mixer's learner.

Each course has one shipped configuration (SHIPPED): the followers its path_follower sections set
(the follower rule's picks, test_robot_configs_hold_the_rules_followers.py) and the learner its
mixer section sets. The bench, the gradient check and the tests run that learner, from those
settings, on the twin of envs/diffdrive_mixing.py, so what they measure is what the ROS graph runs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from improper_ros.api.settings import SETTING_NAMES
from improper_ros.core.learners import own_settings
from improper_ros.envs.diffdrive import DiffDriveConfig
from improper_ros.envs.diffdrive_mixing import MixedFollowersEnv
from improper_ros.experiments.demos.ros_processes import package_config
from improper_ros.experiments.robot.follower_rule import TICK_HZ
from improper_ros.policies.path_followers import FollowerSpec

SHIPPED = {"chicane": "robot_demo.yaml", "rounded_rectangle": "robot_rounded_rectangle.yaml"}
# the robot's gradient learner, which the configurations shipped before halving replaced it (halving races
# fixed mixtures and has no update to check): what the gradient check measures on the robot
GRADIENT_LEARNER = {"algorithm": "blocks", "blocks_unit": "ticks", "blocks_turn": 300, "blocks_settle": 60,
                    "blocks_turns": 2, "blocks_perturbation": 0.5, "blocks_step_size": 0.3, "blocks_context": "4"}


def shipped_config(course: str) -> dict[str, Any]:
    """The shipped robot configuration of `course`, as YAML's dict; ValueError for a course without one."""
    import yaml

    if course not in SHIPPED:
        raise ValueError(f"no shipped robot configuration for course {course!r}; there are {', '.join(SHIPPED)}")
    return yaml.safe_load(package_config(SHIPPED[course]).read_text())


def _section(config: Mapping[str, Any], node: str) -> dict[str, Any]:
    for key in (f"/**/{node}", node):
        if key in config:
            return dict(config[key]["ros__parameters"])
    raise ValueError(f"the configuration has no {node} section")


def followers_of(config: Mapping[str, Any]) -> list[FollowerSpec]:
    """The mixer's controllers, in its order, as the path_follower sections of `config` set them."""
    specs = []
    for name in _section(config, "mixer")["controllers"]:
        p = _section(config, name)
        specs.append(FollowerSpec(name, p["method"], float(p["speed"]), float(p.get("lookahead", 1.0)),
                                  float(p.get("gain", 1.0)), float(p.get("time_constant", 0.3))))
    return specs


def course_of(config: Mapping[str, Any]) -> str:
    return str(_section(config, "diffdrive_sim")["course"])


def learner_settings_of(config: Mapping[str, Any]) -> dict[str, Any]:
    """The mixer section's learner settings (algorithm included), as make_learner takes them."""
    mixer = _section(config, "mixer")
    algorithm = mixer.get("algorithm", "nac")
    settings = {name: value for name, value in mixer.items() if name in SETTING_NAMES and name != "seed"}
    return {**own_settings(algorithm, settings), "algorithm": algorithm}


def twin(course: str, specs: list[FollowerSpec]) -> Callable[[int], MixedFollowersEnv]:
    """A ControlledEnv factory: the twin is deterministic, its randomness is the controller draws (the seed's)."""
    return lambda seed: MixedFollowersEnv(specs, DiffDriveConfig(course=course))


def learned_from_checkpoint(course: str, path: Path) -> list[float]:
    """The answer (output_probabilities) of the learner in a mixer checkpoint written with `course`'s shipped
    configuration; ValueError when there is none or it does not fit that configuration's learner."""
    from improper_ros.api.learn import make_learner
    from improper_ros.core.checkpoint import load_checkpoint
    from improper_ros.core.checkpoint_schema import check_mixer_checkpoint

    config = shipped_config(course)
    specs = followers_of(config)
    settings = learner_settings_of(config)
    payload = load_checkpoint(path)
    if payload is None:
        raise ValueError(f"{path}: no checkpoint (the mixer wrote none)")
    check_mixer_checkpoint(payload, [spec.name for spec in specs], settings["algorithm"])
    learner = make_learner(settings, len(specs), MixedFollowersEnv.state_dim)
    learner.load_state_dict(payload["learner"])
    return learner.output_probabilities().tolist()


def twin_window(course: str, probabilities: Sequence[float], warmup: float, window: float, seed: int = 0) -> dict:
    """A fixed mixture of `course`'s shipped followers held on the in-process twin from the start at rest: mean and
    max |cte| and departures over [warmup, warmup + window) sim s, the stretch the ROS benches measure (their
    clock starts when the robot starts moving, which the twin's does at its first tick)."""
    from improper_ros.core.mixture import sample
    from improper_ros.core.rollout import UniformStream
    from improper_ros.envs.diffdrive import TrackStats

    env = twin(course, followers_of(shipped_config(course)))(seed)
    probs, uniforms = np.asarray(probabilities, dtype=float), UniformStream(seed)
    try:
        env.reset()
        for _ in range(int(round(warmup * TICK_HZ))):
            env.step(sample(probs, uniforms.next()))
        env.robot.stats = TrackStats()
        for _ in range(int(round(window * TICK_HZ))):
            env.step(sample(probs, uniforms.next()))
        stats = env.robot.stats
        return {"mean_abs_cte": stats.mean_abs_cte, "max_abs_cte": stats.max_abs_cte, "departures": stats.departures}
    finally:
        env.close()
