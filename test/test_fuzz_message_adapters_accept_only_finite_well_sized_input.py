"""Fuzz the message adapters: every input is either accepted as finite and well sized, or InputRejected.

The mixer node relies on exactly one exception type (InputRejected) to count
and drop bad input; any other exception would escape its callback and stop
`rclpy.spin`. The oracle here is written from DESIGN.md ("NaN/inf or
wrong-sized state/reward/command is rejected"), independently of the adapters.
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Twist
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray, Int32

from improper_ros.nodes.message_adapters import InputRejected, check_command, check_reward, state_to_array

# a few thousand cases per adapter: each is microseconds, the whole file takes a few seconds
FUZZ = settings(max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow])

NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
EXTREME = st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 1e300, -1e300, 1.7976931348623157e308, -1.7976931348623157e308])
# mostly ordinary numbers, with NaN/inf and extremes often enough to matter in short lists
NUMBER = st.one_of(st.floats(-1e6, 1e6), NON_FINITE, EXTREME, st.floats(allow_nan=True, allow_infinity=True))
VALUES = st.lists(NUMBER, max_size=8)
INT32 = st.integers(-(2**31), 2**31 - 1)


def finite(values: list[float]) -> bool:
    return all(math.isfinite(v) for v in values)


@st.composite
def states(draw: st.DrawFn) -> tuple[object, list[float]]:
    """A JointState or Float64MultiArray and the values the mixer's state vector must hold."""
    if draw(st.booleans()):
        position, velocity = draw(VALUES), draw(VALUES)
        return JointState(position=position, velocity=velocity), position + velocity
    data = draw(VALUES)
    return Float64MultiArray(data=data), data


@FUZZ
@given(states(), st.integers(0, 9))
def test_state_is_accepted_exactly_when_finite_nonempty_and_of_the_expected_size(
    drawn: tuple[object, list[float]], expected_size: int
) -> None:
    msg, values = drawn
    valid = bool(values) and finite(values) and (expected_size == 0 or len(values) == expected_size)
    try:
        state = state_to_array(msg, expected_size)
    except InputRejected:
        assert not valid, f"valid state {values} rejected"
        return
    assert valid, f"malformed state {values} (expected size {expected_size}) accepted"
    assert state.dtype == float and np.all(np.isfinite(state))
    np.testing.assert_array_equal(state, np.asarray(values, dtype=float))


@FUZZ
@given(NUMBER)
def test_reward_is_accepted_exactly_when_finite(value: float) -> None:
    message = Float64(data=value)
    try:
        reward = check_reward(message.data)
    except InputRejected:
        assert not math.isfinite(value)
        return
    assert math.isfinite(value) and reward == value


@st.composite
def commands(draw: st.DrawFn) -> tuple[object, list[float]]:
    """A command of each numeric type the mixer forwards, with its numeric payload."""
    kind = draw(st.sampled_from(["int32", "float64", "array", "twist"]))
    if kind == "int32":
        value = draw(INT32)
        return Int32(data=value), [float(value)]
    if kind == "float64":
        value = draw(NUMBER)
        return Float64(data=value), [value]
    if kind == "array":
        data = draw(VALUES)
        return Float64MultiArray(data=data), data
    fields = draw(st.lists(NUMBER, min_size=6, max_size=6))
    twist = Twist()
    for name, value in zip(("x", "y", "z"), fields[:3], strict=True):
        setattr(twist.linear, name, value)
    for name, value in zip(("x", "y", "z"), fields[3:], strict=True):
        setattr(twist.angular, name, value)
    return twist, fields


def payload(msg: object) -> list[float]:
    if isinstance(msg, Twist):
        return [msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.x, msg.angular.y, msg.angular.z]
    data = msg.data
    return [float(v) for v in data] if not isinstance(data, int | float) else [float(data)]


# finite limits only: what _validate_parameters is meant to let through (non-finite ones: see the node fuzz)
LIMITS = st.one_of(
    st.just(()),
    st.tuples(st.floats(-1e9, 1e9), st.floats(-1e9, 1e9)).map(lambda pair: tuple(sorted(pair))),
)


@FUZZ
@given(commands(), LIMITS)
def test_command_is_rejected_exactly_when_a_field_is_not_finite_and_is_clamped_otherwise(
    drawn: tuple[object, list[float]], limits: tuple[float, ...]
) -> None:
    msg, values = drawn
    try:
        checked = check_command(msg, limits)
    except InputRejected:
        assert not finite(values), f"finite command {values} rejected"
        return
    assert finite(values), f"command {values} with NaN/inf accepted"
    out = payload(checked)
    assert len(out) == len(values) and finite(out)
    if limits:
        low, high = limits
        if isinstance(msg, Int32):
            # integers clamp to the integers inside [low, high] when there are any
            low, high = math.ceil(low), math.floor(high)
        if low <= high:
            assert all(low <= v <= high for v in out), (values, limits, out)
    else:
        assert out == values
