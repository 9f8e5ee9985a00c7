"""The mixer's last line of defence: no callback's exception ends the process.

An exception out of a subscription, timer, service or parameter callback
ends rclpy's spin (and node_main's lean loop re-raises one from the
executor's thread), so one unforeseen input or state would stop the robot's
mixer for good. Every callback the mixer registers goes through
`CallbackGuard.wrap(name, callback)`: an exception is counted under the
callback's name (`/diagnostics` shows `callback_errors` and
`callback_error_<name>`), logged as a WARN at most once per `period` seconds
per callback (with how many were held back), and the callback returns its
fallback (a refused parameter change, a failed service response, or
nothing). Known bad input is still rejected where it arrives, with its own
counter; the guard is for what nothing else caught, and the fuzz tests
assert it caught nothing.

ExternalShutdownException (the context is going away) still propagates: it
ends the spin on purpose.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from rclpy.executors import ExternalShutdownException

PERIOD = 5.0  # seconds between two WARNs of one callback


class CallbackGuard:
    """Wraps callbacks so that an exception is counted and warned about instead of raised."""

    def __init__(self, logger: Any, period: float = PERIOD, clock: Callable[[], float] = time.monotonic) -> None:
        self.logger = logger
        self.period = period
        self.clock = clock
        self.errors: dict[str, int] = {}
        self.last_error = ""
        self._warned: dict[str, tuple[float, int]] = {}  # name -> (when it last warned, errors count then)

    def wrap(self, name: str, callback: Callable[..., Any],
             fallback: Callable[..., Any] | None = None) -> Callable[..., Any]:
        """`callback`, guarded; on an exception fallback(error, *args) is returned (None without one)."""

        def guarded(*args: Any) -> Any:
            try:
                return callback(*args)
            except ExternalShutdownException:
                raise
            except Exception as error:  # noqa: BLE001 - counted and logged: the mixer must keep running
                self.caught(name, error)
                return None if fallback is None else fallback(error, *args)

        return guarded

    def caught(self, name: str, error: BaseException) -> None:
        count = self.errors[name] = self.errors.get(name, 0) + 1
        self.last_error = f"{name}: {type(error).__name__}: {error}"
        now = self.clock()
        warned_at, count_then = self._warned.get(name, (-float("inf"), 0))
        if now - warned_at < self.period:
            return
        held_back = count - count_then - 1
        more = f" ({held_back} more since the last warning)" if held_back > 0 else ""
        self.logger.warn(f"callback {name} raised {type(error).__name__}: {error}{more}; counted in "
                         f"/diagnostics callback_error_{name}, the mixer keeps running")
        self._warned[name] = (now, count)

    @property
    def total(self) -> int:
        return sum(self.errors.values())

    def diagnostics(self) -> dict[str, Any]:
        values: dict[str, Any] = {"callback_errors": self.total}
        values.update({f"callback_error_{name}": count for name, count in sorted(self.errors.items())})
        if self.last_error:
            values["last_callback_error"] = self.last_error
        return values
