"""twist_mux's parameter layout in the mixer: `topics.<name>.*` and `locks.<name>.*`, read from the overrides.

A twist_mux YAML file works as it is (only the node name is remapped):

    topics:
      navigation: {topic: nav_vel, timeout: 0.5, priority: 10}
    locks:
      e_stop: {topic: e_stop, timeout: 0.0, priority: 255}

twist_mux lets rclcpp declare every parameter found in the overrides
(automatically_declare_parameters_from_overrides) and then lists the
prefixes under `topics` and `locks`. Declaring everything automatically
would collide with the mixer's own declarations (twist_mux's regression
#60), so here the overrides are read, and each `<group>.<name>.{topic,
timeout, priority}` found is declared explicitly, read-only (twist_mux reads
them once) and with a descriptor. A name is everything between the group and
the last dot, as twist_mux's prefixes are. A missing field is an error naming
it, as in twist_mux ("could not load parameter ..."); so is a bad value, where
twist_mux would throw or silently misbehave: a negative timeout or a priority
that is not an integer. A priority outside [0, 255] is clamped with a warning,
as twist_mux does.

The parameters this package used before (`locks` as a list of Bool topics,
`lock_timeout`, `fallback_controller`) are refused with a pointer to their
replacement: a safety setting must not be ignored silently.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidTopicNameException
from rclpy.node import Node
from rclpy.validate_topic_name import validate_topic_name

from improper_ros.core.arbitration import MAX_PRIORITY, MIXTURE, Source
from improper_ros.nodes.rclpy_private import parameter_overrides

FIELDS = ("topic", "timeout", "priority")
GROUPS = ("topics", "locks")
REPLACED = {
    "locks": "a list of Bool topics was replaced by twist_mux's locks.<name>.{topic, timeout, priority}",
    "lock_timeout": "replaced by each lock's own locks.<name>.timeout",
    "fallback_controller": "replaced by a twist_mux input below mixture_priority, "
    "topics.<name>.{topic: controllers/<name>/command, timeout, priority}",
}
MIGRATION = "see doc/guides/twist_mux.md, 'Migrating from locks, lock_timeout and fallback_controller'"
DEFAULT_MIXTURE_PRIORITY = 1


@dataclass(frozen=True)
class ArbitrationConfig:
    inputs: list[Source]
    locks: list[Source]
    warnings: list[str]


def override_values(node: Node) -> dict[str, Any]:
    """name -> value of every override the node was started with (params files, -p, constructor).

    rclpy has no public accessor for them (rclpy_private.parameter_overrides); twist_mux reaches
    the same set through rclcpp's automatic declaration.
    """
    return {name: parameter.value for name, parameter in parameter_overrides(node).items()}


def check_replaced(overrides: Mapping[str, Any]) -> None:
    for name, why in REPLACED.items():
        if name in overrides:
            raise ValueError(f"parameter '{name}': {why}; {MIGRATION}")


def sources_from_overrides(overrides: Mapping[str, Any], group: str) -> tuple[list[Source], list[str]]:
    """The inputs (group "topics") or locks ("locks") in the overrides, and warnings; ValueError naming
    the parameter for a missing or bad field."""
    fields: dict[str, dict[str, Any]] = {}
    for key, value in overrides.items():
        if not key.startswith(group + "."):
            continue
        name, _, field = key[len(group) + 1:].rpartition(".")
        if name and field in FIELDS:
            fields.setdefault(name, {})[field] = value
    sources, warnings = [], []
    for name in sorted(fields):
        given = fields[name]
        prefix = f"{group}.{name}"
        for field in FIELDS:
            if field not in given:
                raise ValueError(f"could not load parameter '{prefix}.{field}' (needs topic, timeout and priority)")
        topic, timeout, priority = (given[f] for f in FIELDS)
        if not isinstance(topic, str):
            raise ValueError(f"parameter '{prefix}.topic' must be a topic name, got {topic!r}")
        try:
            validate_topic_name(topic)
        except InvalidTopicNameException as error:
            reason = str(error).splitlines()[0].rstrip(": ")  # the rest draws a caret under the name
            raise ValueError(f"parameter '{prefix}.topic': {topic!r}: {reason}") from None
        seconds = isinstance(timeout, int | float) and not isinstance(timeout, bool)
        if not seconds or not math.isfinite(timeout) or timeout < 0:
            raise ValueError(f"parameter '{prefix}.timeout' must be seconds >= 0 (0 = never expires), got {timeout!r}")
        if isinstance(priority, bool) or not isinstance(priority, int):
            raise ValueError(f"parameter '{prefix}.priority' must be an integer in [0, {MAX_PRIORITY}]: {priority!r}")
        source = Source(name, topic, float(timeout), priority)
        if source.clamped_priority != priority:
            warnings.append(f"{prefix}.priority {priority} clamped to {source.clamped_priority} (as twist_mux does)")
        if group == "topics" and source.clamped_priority == 0:
            warnings.append(f"{prefix}.priority 0 never wins (as in twist_mux): nothing from {topic} is forwarded")
        sources.append(source)
    return sources, warnings


def declare_arbitration_parameters(node: Node) -> ArbitrationConfig:
    """Declare the arbitration parameters and the twist_mux sources found in the overrides."""
    overrides = override_values(node)
    check_replaced(overrides)
    d = node.declare_parameter
    d(
        "mixture_priority",
        DEFAULT_MIXTURE_PRIORITY,
        ParameterDescriptor(
            description=f"priority of the learned mixture among the topics.* inputs (twist_mux's, 1-{MAX_PRIORITY}); "
            "overrides win ties",
            integer_range=[IntegerRange(from_value=1, to_value=MAX_PRIORITY)],
        ),
    )
    d(
        "zero_on_lock",
        False,
        ParameterDescriptor(
            description="publish one zero command when a lock starts masking the input being forwarded "
            "(twist_mux pull request #42; off as there)"
        ),
    )
    d(
        "use_stamped",
        True,
        ParameterDescriptor(
            description="twist_mux's use_stamped: inputs and output are geometry_msgs/TwistStamped (false: Twist) "
            "when the commands are twists or no controllers are configured",
            read_only=True,
        ),
    )
    inputs, input_warnings = sources_from_overrides(overrides, "topics")
    locks, lock_warnings = sources_from_overrides(overrides, "locks")
    if MIXTURE in {source.name for source in inputs}:
        raise ValueError(f"parameter 'topics.{MIXTURE}.topic': {MIXTURE!r} is the learned mixture's input name")
    for group, sources in (("topics", inputs), ("locks", locks)):
        kind = "input" if group == "topics" else "lock"
        for source in sources:
            prefix = f"{group}.{source.name}"
            d(f"{prefix}.topic", source.topic, ParameterDescriptor(
                description=f"twist_mux {kind} {source.name}: topic", read_only=True))
            d(f"{prefix}.timeout", overrides[f"{prefix}.timeout"], ParameterDescriptor(
                description=f"twist_mux {kind} {source.name}: seconds until it expires; 0 = never", read_only=True))
            d(f"{prefix}.priority", source.priority, ParameterDescriptor(
                description=f"twist_mux {kind} {source.name}: priority in [0, {MAX_PRIORITY}]", read_only=True))
    return ArbitrationConfig(inputs, locks, input_warnings + lock_warnings)
