"""Messages in and out of numpy, with the checks that keep bad input out.

Every function raises InputRejected with a reason instead of letting a NaN,
a wrong size or an unknown type reach the learner or the actuator.
"""

from __future__ import annotations

import importlib
import math
from array import array
from collections.abc import Sequence
from typing import Any

import numpy as np
from rclpy.type_support import NoTypeSupportImportedException, check_is_valid_msg_type
from std_msgs.msg import Float64MultiArray, MultiArrayDimension


class InputRejected(ValueError):
    """A message that must not be used; str() says why."""


def import_message_type(name: str) -> type:
    """'std_msgs/msg/Int32' (or 'std_msgs/Int32') -> the message class; ValueError unless it is one.

    Only a ROS message class passes: its rosidl type support is checked (rclpy's own check), so
    `os/path/join` (a function) or `std_srvs/srv/Trigger` (a service) cannot become a topic type.
    """
    parts = name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts) or parts[1] != "msg":
        raise ValueError(f"message type {name!r} is not of the form package/msg/Type")
    try:
        module = importlib.import_module(f"{parts[0]}.{parts[1]}")
        cls = getattr(module, parts[2])
    except (ImportError, AttributeError):
        raise ValueError(f"message type {name!r} is not installed") from None
    try:
        check_is_valid_msg_type(cls)
    except (AttributeError, RuntimeError, NoTypeSupportImportedException):
        raise ValueError(f"{name!r} is not a ROS message type (it has no rosidl message type support)") from None
    return cls


def check_state_type(cls: type) -> None:
    """ValueError unless state_to_array can read messages of `cls`."""
    if type_name(cls) not in STATE_TYPES:
        raise ValueError(f"the mixer cannot read {type_name(cls)} states; it reads {STATE_TYPES_IN_WORDS}")


def state_to_array(msg: Any, expected_size: int = 0) -> np.ndarray:
    """JointState -> [positions..., velocities...]; Float64MultiArray -> data."""
    if hasattr(msg, "position"):
        # rosidl hands float64[] fields over as array('d'): numpy reads them as buffers
        state = np.concatenate((np.asarray(msg.position, dtype=float), np.asarray(msg.velocity, dtype=float)))
    elif hasattr(msg, "data"):
        state = np.asarray(msg.data, dtype=float)
    else:
        raise InputRejected(f"unsupported state type {type(msg).__name__}")
    if state.size == 0:
        raise InputRejected("empty state")
    if expected_size and state.size != expected_size:
        raise InputRejected(f"state has {state.size} values, expected {expected_size}")
    if not np.all(np.isfinite(state)):
        raise InputRejected("state holds NaN or inf")
    return state


def check_reward(value: float) -> float:
    if not math.isfinite(value):
        raise InputRejected("reward is NaN or inf")
    return float(value)


_SCALAR_TYPES = ("Float64", "Float32", "Int8", "Int16", "Int32", "Int64", "UInt8", "UInt16", "UInt32", "UInt64")
_SCALAR_NAMES = frozenset(f"std_msgs/msg/{t}" for t in _SCALAR_TYPES)
_ARRAY_TYPES = tuple(f"{t}MultiArray" for t in _SCALAR_TYPES)
_ARRAY_NAMES = frozenset(f"std_msgs/msg/{t}" for t in _ARRAY_TYPES)
_TWIST_FIELDS = ("linear.x", "linear.y", "linear.z", "angular.x", "angular.y", "angular.z")
_TWISTS = frozenset(("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped"))
# what state_to_array reads: JointState's positions and velocities, a numeric MultiArray's data
STATE_TYPES = ("sensor_msgs/msg/JointState", *(f"std_msgs/msg/{t}" for t in _ARRAY_TYPES))
STATE_TYPES_IN_WORDS = f"sensor_msgs/msg/JointState or std_msgs/msg/{{{','.join(_SCALAR_TYPES)}}}MultiArray"
# the command types whose numbers command_limits applies to; any other type is forwarded untouched
CLAMPED_FIELDS: dict[str, tuple[str, ...]] = {
    **{f"std_msgs/msg/{t}": ("data",) for t in (*_SCALAR_TYPES, *_ARRAY_TYPES)},
    "geometry_msgs/msg/Twist": _TWIST_FIELDS,
    "geometry_msgs/msg/TwistStamped": tuple(f"twist.{f}" for f in _TWIST_FIELDS),
}


def type_name(msg_or_type: Any) -> str:
    """'std_msgs/msg/Float64' for a message (or its class)."""
    cls = msg_or_type if isinstance(msg_or_type, type) else type(msg_or_type)
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def numeric_fields(msg: Any) -> list[str]:
    """Names of the numeric payload fields that command_limits apply to (none for other types)."""
    return list(CLAMPED_FIELDS.get(type_name(msg), ()))


def check_limits(values: np.ndarray, limits: Sequence[float], what: str) -> None:
    """InputRejected if any value lies outside limits = [low, high] (no limits: anything finite)."""
    if len(limits) == 2 and values.size and (values.min() < limits[0] or values.max() > limits[1]):
        raise InputRejected(f"{what} outside [{limits[0]:g}, {limits[1]:g}]")


def discover_type(topics_and_types: Sequence[tuple[str, Sequence[str]]], wanted: Sequence[str]) -> str | None:
    """The one message type the graph advertises on the wanted topics, None while none is.

    Several types on those topics is a misconfigured graph: ValueError, as
    the mixer forwards exactly one type.
    """
    found = {t for name, types in topics_and_types if name in wanted for t in types}
    if len(found) > 1:
        raise ValueError(f"topics {list(wanted)} carry several types: {sorted(found)}")
    return next(iter(found), None)


def _get(msg: Any, path: str) -> Any:
    for part in path.split("."):
        msg = getattr(msg, part)
    return msg


def _set(msg: Any, path: str, value: Any) -> None:
    *head, last = path.split(".")
    for part in head:
        msg = getattr(msg, part)
    setattr(msg, last, value)


def check_command(msg: Any, limits: Sequence[float] = (), size: int = 0) -> Any:
    """Reject non-finite numeric commands (and arrays of another size than `size`, when set);
    clamp to limits = [low, high] (all numeric fields) if given. Other types pass untouched."""
    data = getattr(msg, "data", None)
    if not limits:
        name = type_name(msg)
        if type(data) in (int, float) and name in _SCALAR_NAMES:
            if not math.isfinite(data):
                raise InputRejected("command field data holds NaN or inf")
            return msg  # std_msgs scalar, no limits: the whole check is one isfinite
        if name in _TWISTS:
            # field by field, no numpy: a joystick's path is latency-critical (a bad twist falls through
            # to the loop below, which names the field)
            twist = msg.twist if name == "geometry_msgs/msg/TwistStamped" else msg
            linear, angular = twist.linear, twist.angular
            if all(map(math.isfinite, (linear.x, linear.y, linear.z, angular.x, angular.y, angular.z))):
                return msg
    fields = numeric_fields(msg)
    if size and fields == ["data"] and not isinstance(msg.data, int | float) and len(msg.data) != size:
        raise InputRejected(f"command has {len(msg.data)} values, expected {size}")
    for path in fields:
        value = _get(msg, path)
        values = np.asarray(value, dtype=float).ravel()
        if not np.all(np.isfinite(values)):
            raise InputRejected(f"command field {path} holds NaN or inf")
        if len(limits) == 2:
            low, high = limits
            if isinstance(value, int):
                # the integers inside [low, high]; an infinite bound (not validated at start-up) bounds nothing
                if math.isfinite(low):
                    value = max(value, math.ceil(low))
                if math.isfinite(high):
                    value = min(value, math.floor(high))
                _set(msg, path, int(value))
            elif isinstance(value, float):
                _set(msg, path, float(min(max(value, low), high)))
            else:
                _set(msg, path, np.clip(values, low, high).tolist())
    return msg


def array_size(msg: Any) -> int:
    """Values in a numeric array command (a std_msgs MultiArray's data); 0 for any other message."""
    data = getattr(msg, "data", None)
    if data is None or isinstance(data, int | float | str):
        return 0  # the scalars' fast way out: the mixer asks for every command until a size is fixed
    return len(data) if type_name(msg) in _ARRAY_NAMES else 0


def labelled_array(values: Sequence[float], labels: Sequence[str]) -> Float64MultiArray:
    """Float64MultiArray whose single dimension's label is the comma-joined names."""
    return LabelledArray().fill(values, labels)


class LabelledArray:
    """One labelled_array message, re-filled per publish (the mixer sends two per tick).

    The layout is rebuilt only when the labels change, and the data goes in
    as array('d'), which rosidl copies as a buffer; a Python list is
    range-checked element by element.
    """

    def __init__(self) -> None:
        self.msg = Float64MultiArray()
        self._labels: tuple[str, ...] | None = None

    def fill(self, values: Sequence[float], labels: Sequence[str]) -> Float64MultiArray:
        labels = tuple(labels)
        if labels != self._labels or len(values) != self.msg.layout.dim[0].size:
            self.msg.layout.dim = [MultiArrayDimension(label=",".join(labels), size=len(values), stride=len(values))]
            self._labels = labels
        self.msg.data = array("d", values)
        return self.msg
