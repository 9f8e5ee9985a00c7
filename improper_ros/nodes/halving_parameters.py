"""The mixer's parameters of the halving learner (core/halving.py), declared with the learner's defaults.

Every field of HalvingConfig but theta_init becomes `halving_<field>`. All are read-only: a race run
with two grids or block lengths compares mixtures that were not scored alike, so a new setting takes
a restart (with a checkpoint, the race goes on where it was only under the same settings).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from improper_ros.core.halving import HalvingConfig
from improper_ros.core.learners import HALVING_FIELDS

_DESCRIPTIONS: dict[str, tuple[str, dict[str, Any]]] = {
    "grid_step": ("halving: the grid's step, 1/n (every mixture raced is a multiple of it)",
                  {"floating_point_range": [FloatingPointRange(from_value=0.0, to_value=1.0)]}),
    "block": ("halving: ticks a mixture is held for one block, B",
              {"integer_range": [IntegerRange(from_value=1, to_value=10_000_000)]}),
    "settle": ("halving: ticks at the start of a block that are not scored, W < B (the last block's state)",
               {"integer_range": [IntegerRange(from_value=0, to_value=10_000_000)]}),
    "blocks": ("halving: blocks each mixture plays in the first round, n_0 (n_r = n_0 2^r)",
               {"integer_range": [IntegerRange(from_value=1, to_value=10_000)]}),
    "keep": ("halving: kappa, the fraction of the mixtures kept for the next round, (0, 1)",
             {"floating_point_range": [FloatingPointRange(from_value=0.0, to_value=1.0)]}),
    "context": ("halving: comma-separated state indices the controllers do not move (e.g. a course's curvature "
                "ahead); the reward's baseline on them is taken out of every score; empty = none", {}),
}
HALVING_PARAMETERS = tuple(f"halving_{name}" for name in HALVING_FIELDS)


def declare_halving_parameters(node: Node) -> None:
    defaults = {f.name: f.default for f in fields(HalvingConfig)}
    defaults["context"] = ""  # a ROS parameter cannot be an empty integer array: the indices as text
    for name in HALVING_FIELDS:
        description, ranges = _DESCRIPTIONS[name]
        node.declare_parameter(f"halving_{name}", defaults[name],
                               ParameterDescriptor(description=description, read_only=True, **ranges))


def halving_settings(values: Mapping[str, Any]) -> dict[str, Any]:
    return {name: values.get(name) for name in HALVING_PARAMETERS}
