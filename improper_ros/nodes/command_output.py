"""What the mixer publishes on `command`: its type, the conversion into it, the zero command.

With twist commands (or no controllers, the twist_mux case) the output is
twist_mux's: geometry_msgs/TwistStamped with `use_stamped` (the default, as
twist_mux's now, and what the Jazzy stack it feeds expects: diff_drive_controller
takes TwistStamped, Nav2 has moved to it), else Twist; override inputs carry that
type and controllers publishing the other twist type are converted. A
converted or zero TwistStamped carries the current time in its header. Any
other command type is forwarded as it is, and overrides must carry it too;
its "zero" is the default-constructed message.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from geometry_msgs.msg import Twist, TwistStamped
from rclpy.clock import Clock

TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"


def output_type_name(command_type: str, use_stamped: bool, learning: bool) -> str:
    """The type on `command` (and on every override input) for controllers of command_type."""
    if not learning or command_type in (TWIST, TWIST_STAMPED):
        return TWIST_STAMPED if use_stamped else TWIST
    return command_type


def converter(source: type, target: type, clock: Clock) -> Callable[[Any], Any] | None:
    """A function turning source messages into target ones; None when they are the same type."""
    if source is target:
        return None
    if source is Twist and target is TwistStamped:

        def stamp(msg: Twist) -> TwistStamped:
            out = TwistStamped(twist=msg)
            out.header.stamp = clock.now().to_msg()
            return out

        return stamp
    if source is TwistStamped and target is Twist:
        return lambda msg: msg.twist
    raise ValueError(f"cannot forward {source.__name__} commands as {target.__name__}")


def zero_command(message_type: type, clock: Clock) -> Any:
    """All fields zero; a header stamped now."""
    msg = message_type()
    header = getattr(msg, "header", None)
    if header is not None:
        header.stamp = clock.now().to_msg()
    return msg
