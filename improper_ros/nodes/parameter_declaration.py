"""Declaring a ROS parameter with its descriptor in one call (description, ranges, read-only, allowed values).

`choices` and `check` need a CheckedParameters node: the check runs when the parameter is declared
(a bad start-up value is a one-line `[FATAL]`) and on every change; what is allowed goes into the
descriptor's additional_constraints, which `ros2 param describe` shows.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node


def one_of(choices: Sequence[str]) -> Callable[[Any], str | None]:
    """A value check accepting exactly `choices`."""
    allowed = tuple(choices)

    def check(value: Any) -> str | None:
        return None if value in allowed else f"{value!r} is not one of {', '.join(allowed)}"

    return check


_TOPIC_TOKEN = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
TOPIC_TOKEN = "a name of letters, digits and _ that starts with a letter (one token of a topic name)"


def topic_token(value: Any) -> str | None:
    """A value check: `value` can stand for <name> in a topic such as controllers/<name>/command."""
    return None if isinstance(value, str) and _TOPIC_TOKEN.match(value) else f"{value!r} is not {TOPIC_TOKEN}"


def declare(
    node: Node,
    name: str,
    default: Any,
    description: str,
    floating_point_range: list[FloatingPointRange] | None = None,
    integer_range: list[IntegerRange] | None = None,
    read_only: bool = False,
    choices: Sequence[str] | None = None,
    check: Callable[[Any], str | None] | None = None,
    constraints: str = "",
) -> None:
    """Declare `name`; `choices` or `check` (None for a good value, else the problem) restrict its values,
    `constraints` says in words what `check` allows."""
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if floating_point_range:
        descriptor.floating_point_range = floating_point_range
    if integer_range:
        descriptor.integer_range = integer_range
    if choices is not None:
        check, constraints = one_of(choices), constraints or f"one of {', '.join(choices)}"
    if constraints:
        descriptor.additional_constraints = constraints
    if check is not None:
        node.add_value_check(name, check)
    node.declare_parameter(name, default, descriptor)
