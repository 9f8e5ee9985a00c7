"""What goes out on `command`: twist_mux's type for twists, conversions stamped now, the zero command."""

from __future__ import annotations

import time

import pytest
from requirements import require

require("rclpy")
from geometry_msgs.msg import Twist, TwistStamped  # noqa: E402
from rclpy.clock import Clock  # noqa: E402
from std_msgs.msg import Int32  # noqa: E402

from improper_ros.nodes.command_output import TWIST, TWIST_STAMPED, converter, output_type_name, zero_command  # noqa: E402


def test_output_type_follows_use_stamped_for_twists_and_keeps_other_types() -> None:
    assert output_type_name(TWIST, True, learning=True) == TWIST_STAMPED
    assert output_type_name(TWIST_STAMPED, False, learning=True) == TWIST
    assert output_type_name("", True, learning=False) == TWIST_STAMPED, "no controllers: a twist_mux"
    assert output_type_name("std_msgs/msg/Int32", True, learning=True) == "std_msgs/msg/Int32"


def test_conversions_keep_the_twist_and_stamp_it_now() -> None:
    clock = Clock()
    twist = Twist()
    twist.linear.x, twist.angular.z = 0.4, -0.2
    stamped = converter(Twist, TwistStamped, clock)(twist)
    assert stamped.twist == twist
    assert abs(stamped.header.stamp.sec + stamped.header.stamp.nanosec * 1e-9 - time.time()) < 1.0
    assert converter(TwistStamped, Twist, clock)(stamped) == twist
    assert converter(Int32, Int32, clock) is None
    with pytest.raises(ValueError):
        converter(Int32, Twist, clock)


def test_zero_command_is_all_zero_and_stamped_now() -> None:
    zero = zero_command(TwistStamped, Clock())
    assert zero.twist == Twist() and zero.header.stamp.sec > 0
    assert zero_command(Int32, Clock()) == Int32()
