"""The paper's point on the robot, in process: the demo's three followers (config/robot_demo.yaml, the
rule's picks for the chicane) are each imperfect in their own way, and a fixed mixture of two of them,
switched at 20 Hz, follows the chicane better than any of them alone."""

from __future__ import annotations

import numpy as np
import yaml

from improper_ros.experiments.demos.robot_demo import FOLLOWERS
from improper_ros.experiments.demos.ros_processes import package_config
from improper_ros.experiments.robot.follower_rule import CUT_DISTANCE
from improper_ros.experiments.robot.mixtures import evaluate_fixed
from improper_ros.policies.path_followers import FollowerSpec


def _specs() -> list[FollowerSpec]:
    config = yaml.safe_load(package_config("robot_demo.yaml").read_text())
    return [FollowerSpec(name, p["method"], float(p["speed"]), float(p["lookahead"]))
            for name in FOLLOWERS for p in [config[f"/**/{name}"]["ros__parameters"]]]


def test_a_fixed_mixture_beats_every_follower_alone_on_the_chicane() -> None:
    """Measured (30 sim s each, draws of seed 0, the twin forwarding each follower's commands as they come):
    short_lookahead (0.3 m) leaves the track twice; long_lookahead (2.1 m) 0.055 m mean |cte|, lap 27.8 s;
    careful 0.070 m and no lap in 30 s; the mixture (0.4, 0.6, 0) 0.0202 m with no departure, 0.36 of the
    best follower alone (with sample-and-hold per tick: 5 departures, 0.054, 0.069 and 0.0205 m)."""
    specs = _specs()
    alone = [evaluate_fixed(specs, "chicane", np.eye(3)[i], seed=0) for i in range(3)]
    short, long, careful = alone
    assert short.departures > 0
    assert long.departures == 0 and long.mean_abs_cte >= CUT_DISTANCE
    assert careful.departures == 0 and not careful.mean_abs_cte < CUT_DISTANCE
    assert np.isfinite(long.mean_lap_time)
    assert not np.isfinite(careful.mean_lap_time), "careful completed a lap in 30 s: it does not lose time"
    mixture = evaluate_fixed(specs, "chicane", [0.4, 0.6, 0.0], seed=0)
    best_alone = min(r.mean_abs_cte for r in alone if r.departures == 0)
    assert mixture.departures == 0
    assert mixture.mean_abs_cte <= 0.67 * best_alone, (mixture.mean_abs_cte, best_alone)
