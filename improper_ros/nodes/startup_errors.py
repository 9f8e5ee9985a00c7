"""A node that cannot start says why in one `[FATAL]` line and exits with code 2, never a traceback.

Two places can fail on a user's input: `rclpy.init`, which parses the ROS arguments (`--params-file`,
`-p`, `-r`, `--log-level`) and raises RCLError, and the node's constructor, which declares and checks
its parameters (checked_parameters.StartupParameterError, rclpy's parameter exceptions, the
ValueError of a node's own check). rcl also logs its own "[ERROR] ... Failed to parse global
arguments" line on stderr before raising; `init_or_exit` holds stderr back while init runs, so the
user sees the one line.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import NoReturn, TypeVar

import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

from improper_ros.nodes.rclpy_private import RCLError

T = TypeVar("T")
# what a node's constructor raises for a bad value (a programming error still gives a traceback)
STARTUP_ERRORS = (ValueError, InvalidParameterTypeException, InvalidParameterValueException)
# "Couldn't parse <kind>: '<argument>'. Error: <reason>" -> what that kind of argument allows
_ARGUMENT_KINDS = {
    "params file": "a readable ROS 2 parameter file (YAML, node_name: ros__parameters: name: value; "
    "a list holds one type)",
    "parameter override rule": "-p name:=value (a list holds one type)",
    "remap rule": "-r from:=to",
    "log level": "--log-level [logger:=]debug|info|warn|error|fatal",
}
_RCL_ARGUMENT = re.compile(r"Couldn't parse (?P<kind>[^:]+): '(?P<argument>[^']*)'\. Error: (?P<reason>.*)", re.S)
_SOURCE_LOCATION = re.compile(r",? at \S+:\d+")


def exit_fatal(line: str) -> NoReturn:
    print(f"[FATAL] {line}", file=sys.stderr, flush=True)
    sys.exit(2)


def init_error_line(error: Exception) -> str:
    """RCLError of rclpy.init -> one line naming the argument, the value and what is allowed."""
    message = _SOURCE_LOCATION.sub("", str(error)).strip()
    match = _RCL_ARGUMENT.search(message)
    if match is None:
        return f"cannot start: {message}"
    kind, argument, reason = match["kind"], match["argument"], match["reason"].strip().rstrip(".")
    option, _, value = argument.partition(" ")
    if kind == "params file" and value and not os.path.exists(value):
        reason = "no such file"
    if kind == "parameter override rule" and value.endswith(":="):
        reason = "no value after :=; an empty string is written ''"  # rcl says "error not set"
    allowed = _ARGUMENT_KINDS.get(kind, "see ros2 run --help")
    return f"{option} {value!r} is not allowed ({reason}); allowed: {allowed}"


def construction_error_line(error: Exception) -> str:
    """A start-up parameter error of a node's constructor -> one line."""
    return " ".join(str(error).split())


@contextmanager
def _stderr_held_back() -> Iterator[list[str]]:
    """Collect what C code writes to stderr (fd 2) meanwhile; the caller decides whether to show it."""
    sys.stderr.flush()
    saved = os.dup(2)
    held: list[str] = []
    with tempfile.TemporaryFile(mode="w+b") as capture:
        os.dup2(capture.fileno(), 2)
        try:
            yield held
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            capture.seek(0)
            held.append(capture.read().decode(errors="replace"))


def init_or_exit(args: list[str] | None, **init_options: object) -> None:
    """rclpy.init, or the one-line report and exit 2 on bad ROS arguments."""
    with _stderr_held_back() as held:
        try:
            rclpy.init(args=args, **init_options)
            error = None
        except RCLError as raised:
            error = raised
    if error is not None:
        exit_fatal(init_error_line(error))
    if held and held[0]:
        sys.stderr.write(held[0])  # nothing went wrong: whatever init printed, shown as it was


def build_or_exit(make_node: Callable[[], T]) -> T:
    """make_node(), or the one-line report and exit 2 when it rejects a start-up value."""
    try:
        return make_node()
    except STARTUP_ERRORS as error:
        rclpy.try_shutdown()
        exit_fatal(construction_error_line(error))
