"""The mixer's parameters of the blocks learner (core/blocks.py), declared with the learner's defaults.

Every field of BlocksConfig but theta_init becomes `blocks_<field>`. All but `blocks_unit` can be
set at run time; the learner takes them at its next pair boundary, so one gradient estimate is never
made of two pair lengths. `blocks_unit` (ticks or episodes) is read-only: it changes what a pair counts.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from improper_ros.core.blocks import UNITS, BlocksConfig
from improper_ros.core.learners import BLOCKS_FIELDS
from improper_ros.core.time_scale import TimeScale, pick

_COUNT = [IntegerRange(from_value=1, to_value=10_000_000)]
_DESCRIPTIONS: dict[str, tuple[str, bool, dict[str, Any]]] = {
    "turn": ("blocks: ticks each sign of the perturbation is held, S (unit ticks)", False, {"integer_range": _COUNT}),
    "settle": ("blocks: ticks at the start of a turn that are not scored, W < S (the last turn's state)", False,
               {"integer_range": [IntegerRange(from_value=0, to_value=10_000_000)]}),
    "turn_episodes": ("blocks: whole episodes each sign is held (unit episodes)", False, {"integer_range": _COUNT}),
    "turns": ("blocks: turns of one gradient estimate, even (as many of each sign)", False,
              {"integer_range": [IntegerRange(from_value=2, to_value=10_000, step=2)]}),
    "perturbation": ("blocks: alpha, the perturbation radius in theta", False,
                     {"floating_point_range": [FloatingPointRange(from_value=0.0, to_value=100.0)]}),
    "step_size": ("blocks: eta, the length of a step in theta (normalised by the estimates' RMS)", False,
                  {"floating_point_range": [FloatingPointRange(from_value=0.0, to_value=100.0)]}),
    "step_decay": ("blocks: k0 of eta_k = eta / sqrt(1 + k / k0) after k estimates; 0 = no decay", False,
                   {"floating_point_range": [FloatingPointRange(from_value=0.0, to_value=1e9)]}),
    "square_weight": ("blocks: rho, the newest estimate's weight in their running mean square, (0, 1]", False,
                      {"floating_point_range": [FloatingPointRange(from_value=0.0, to_value=1.0)]}),
    "average_weight": ("blocks: beta, the newest theta's weight in the averaged answer, (0, 1]", False,
                       {"floating_point_range": [FloatingPointRange(from_value=0.0, to_value=1.0)]}),
    "discount": ("blocks: gamma of an episode's return, sum gamma^t r_t (unit episodes), (0, 1]; 1 = the return",
                 False, {"floating_point_range": [FloatingPointRange(from_value=0.0, to_value=1.0)]}),
    "unit": (f"blocks: what a turn counts, {', '.join(UNITS)} (auto: ticks until an episode ends, then episodes)",
             True, {}),
    "context": ("blocks: comma-separated state indices the controllers do not move (e.g. a course's curvature "
                "ahead); the reward's baseline on their history is taken out of every block; empty = none", True, {}),
}
BLOCKS_PARAMETERS = tuple(f"blocks_{name}" for name in BLOCKS_FIELDS)
BLOCKS_LIVE = tuple(f"blocks_{name}" for name, (_, read_only, _) in _DESCRIPTIONS.items() if not read_only)


def declare_blocks_parameters(node: Node) -> None:
    defaults = {f.name: f.default for f in fields(BlocksConfig)}
    defaults["context"] = ""  # a ROS parameter cannot be an empty integer array: the indices as text
    for name in BLOCKS_FIELDS:
        description, read_only, ranges = _DESCRIPTIONS[name]
        node.declare_parameter(f"blocks_{name}", defaults[name],
                               ParameterDescriptor(description=description, read_only=read_only, **ranges))


def blocks_settings(values: Mapping[str, Any]) -> dict[str, Any]:
    return {name: values.get(name) for name in BLOCKS_PARAMETERS}


def auto_settings(settings: Mapping[str, Any], time_scale: TimeScale) -> dict[str, Any]:
    """`algorithm: auto`: the rule's blocks settings for this mixer wherever a blocks_* parameter still holds
    its declared default (a parameter set to another value stays the user's)."""
    _, picked = pick(time_scale)
    declared = {f"blocks_{f.name}": f.default for f in fields(BlocksConfig) if f.name in BLOCKS_FIELDS}
    declared["blocks_context"] = ""
    return {**settings, **{name: value for name, value in picked.items()
                           if name.startswith("blocks_") and settings.get(name) == declared.get(name)}}
