"""Declaring a ROS parameter with its descriptor in one call (description, ranges, read-only)."""

from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node


def declare(
    node: Node,
    name: str,
    default: Any,
    description: str,
    floating_point_range: list[FloatingPointRange] | None = None,
    integer_range: list[IntegerRange] | None = None,
    read_only: bool = False,
) -> None:
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if floating_point_range:
        descriptor.floating_point_range = floating_point_range
    if integer_range:
        descriptor.integer_range = integer_range
    node.declare_parameter(name, default, descriptor)
