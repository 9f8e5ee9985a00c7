"""The robot's shipped configurations, read for the in-process twin: course, followers and the mixer's learner.

Each course has one shipped configuration (SHIPPED): the followers its path_follower sections set
(the follower rule's picks, test_robot_configs_hold_the_rules_followers.py) and the learner its
mixer section sets. The bench, the gradient check and the tests run that learner, from those
settings, on the twin of envs/diffdrive_mixing.py, so what they measure is what the ROS graph runs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from improper_ros.api.settings import SETTING_NAMES
from improper_ros.core.learners import own_settings
from improper_ros.envs.diffdrive import DiffDriveConfig
from improper_ros.envs.diffdrive_mixing import MixedFollowersEnv
from improper_ros.experiments.demos.ros_processes import package_config
from improper_ros.policies.path_followers import FollowerSpec

SHIPPED = {"chicane": "robot_demo.yaml", "rounded_rectangle": "robot_rounded_rectangle.yaml"}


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
