"""The learner under test, named on a command line: the package's default, an algorithm with settings, or a config file.

    default                        the package's default learner for the task (make_learner({}, task=env): auto)
    nac | spge | auto | ...        an algorithm with the package's defaults (auto: core/time_scale.py's pick)
    nac:discount=0.99,variant=paper   an algorithm with settings (values read as YAML scalars)
    config:config/robot_demo.yaml  the mixer section's learner settings of a parameter file
    LABEL=SPEC                     any of these under a name of its own (e.g. ctx=nac:policy_features=bias_state)

A spec becomes a settings mapping as the package's API takes it (make_learner refuses unknown
names, naming the nearest). From a config file the learner settings are the mixer section's
ros__parameters that the API knows (the rest are the node's: controllers, topics, ticks) less its
seed: the bench seeds every run itself. The learner is built per task and seed (build_learner) for
that task's environment, so an unset algorithm is auto's pick for its time scale: the task's start
unless the spec sets theta_init, and a contextual policy's feature scale unless the spec sets
policy_feature_scale.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from improper_ros.api.learn import make_learner
from improper_ros.api.settings import SETTING_NAMES
from improper_ros.core.learner import Learner
from improper_ros.core.learners import OWN_SETTINGS
from improper_ros.core.time_scale import TimeScale

DEFAULT = "default"
BENCH_SETS = ("seed",)  # what a spec may not fix: the bench sets it per run
STAND_IN = TimeScale(episodic=False)  # a task to check a spec against before any task is built (auto resolves)


@dataclass(frozen=True)
class LearnerSpec:
    label: str
    text: str
    settings: dict[str, Any]

    def as_dict(self) -> dict[str, Any]:
        return {"label": self.label, "spec": self.text, "settings": self.settings}


def parse_spec(text: str) -> LearnerSpec:
    """A LearnerSpec from its command-line text; ValueError naming what is wrong."""
    text = text.strip()
    label, spec = text, text
    equals, colon = text.find("="), text.find(":")
    if equals > 0 and (colon < 0 or equals < colon):
        label, spec = text[:equals].strip(), text[equals + 1:].strip()
    if not spec:
        raise ValueError(f"learner {text!r}: empty specification")
    if spec == DEFAULT:
        settings: dict[str, Any] = {}
    elif spec.startswith("config:"):
        settings = config_settings(Path(spec.removeprefix("config:")))
    else:
        algorithm, _, rest = spec.partition(":")
        settings = {"algorithm": algorithm.strip(), **_pairs(rest, text)}
    for name in BENCH_SETS:
        if name in settings:
            raise ValueError(f"learner {text!r}: {name} is set by the bench for every run")
    make_learner(settings, 2, 1, task=STAND_IN)  # refuses unknown names and bad values now, not in a worker
    return LearnerSpec(label, text, settings)


def _split(text: str) -> list[str]:
    """Split on the commas outside brackets, so a list value ([0.3, 0.7]) stays whole."""
    parts, depth, current = [], 0, ""
    for char in text:
        depth += {"[": 1, "]": -1}.get(char, 0)
        if char == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += char
    return [part.strip() for part in [*parts, current] if part.strip()]


def _pairs(text: str, whole: str) -> dict[str, Any]:
    settings = {}
    for pair in _split(text):
        name, equals, value = pair.partition("=")
        if not equals or not name.strip():
            raise ValueError(f"learner {whole!r}: {pair!r} is not name=value")
        settings[name.strip()] = yaml.safe_load(value)
    return settings


def config_settings(path: Path) -> dict[str, Any]:
    """The learner settings of the mixer section (a key ending in 'mixer') of a ROS parameter file."""
    try:
        document = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as error:
        raise ValueError(f"config {path}: cannot read it ({error})") from None
    sections = [value for key, value in (document or {}).items() if str(key).rsplit("/", 1)[-1] == "mixer"] \
        if isinstance(document, dict) else []
    if len(sections) != 1 or not isinstance(sections[0], dict) or \
            not isinstance(sections[0].get("ros__parameters"), dict):
        raise ValueError(f"config {path}: expected one mixer section with ros__parameters")
    parameters = sections[0]["ros__parameters"]
    return {k: v for k, v in parameters.items() if k in SETTING_NAMES and k not in BENCH_SETS}


def build_learner(settings: dict[str, Any], num_controllers: int, state_dim: int, seed: int,
                  start: Sequence[float] | None, state_scale: float, task: Any = None) -> Learner:
    """The spec's learner for one run: seeded; from `start` (None: its own) unless the spec sets theta_init
    or its algorithm has no start (fixed);
    for `task` (the run's environment: an unset algorithm is auto's pick for it; None: nac)."""
    settings = dict(settings)
    algorithm = settings.get("algorithm", "nac" if task is None else "auto")
    takes_a_start = "theta_init" in OWN_SETTINGS.get(algorithm, ())  # fixed holds its own probabilities
    if start is not None and takes_a_start and settings.get("theta_init") is None:
        settings["theta_init"] = [math.log(p) for p in start]
    if settings.get("policy_features") not in (None, "none") and settings.get("policy_feature_scale") is None:
        settings["policy_feature_scale"] = state_scale
    settings["seed"] = seed
    return make_learner(settings, num_controllers, state_dim, seed=seed, task=task)
