"""Priority arbitration between command inputs under locks, as twist_mux 4.x decides it (no ROS).

Read from twist_mux's topic_handle.hpp and twist_mux.cpp:

- A source (input or lock) with timeout T > 0 has expired when its last
  message is older than T; one never heard has expired (twist_mux's stamps
  start at 0). T = 0 never expires, so an input with timeout 0 is unmasked
  from the start, even before it speaks (twist_mux's own test gives such an
  input the lowest priority).
- A lock is engaged while its last std_msgs/Bool was true, or while it has
  expired: the fail-safe for a dead e-stop publisher.
- The lock priority is the highest priority of the engaged locks, 0 if none.
  An input is masked when it has expired or its priority is strictly below
  the lock priority; an input of equal priority is not masked.
- The winner is the unmasked input of highest priority. twist_mux searches
  from priority 0 with a strict comparison, so an input of priority 0 never
  wins, and of equal priorities the first in its list wins: rclcpp lists
  parameter prefixes sorted by name, so the first by name.
- Priorities are clamped to [0, 255].
- The winner's messages are forwarded as they arrive (`on_input` says
  whether), not on a tick: nothing is published while nothing is eligible.

Beyond twist_mux (improper_ros):

- The learned mixture is one more input, `MIXTURE`, at its own priority. It
  counts as fresh while the mixer has a controller it could forward (the
  caller says so); it loses ties to configured inputs.
- `refresh` follows the active input (the winner, None = idle) and reports
  each change; with `zero_on_lock` a change whose previous input is now
  masked by a lock is a brake: one zero command, so the robot stops at once
  instead of waiting for a downstream timeout (twist_mux pull request #42).

Times are seconds on any one clock the caller chooses.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

MIXTURE = "mixture"
MAX_PRIORITY = 255


@dataclass(frozen=True)
class Source:
    """One input or lock: twist_mux's `<name>.{topic, timeout, priority}`."""

    name: str
    topic: str
    timeout: float
    priority: int

    @cached_property  # read per input per tick; a frozen Source never changes it
    def clamped_priority(self) -> int:
        return min(max(int(self.priority), 0), MAX_PRIORITY)


@dataclass(frozen=True)
class Hold:
    """Why the mixture may not forward now: "overridden" by an input, or "masked" by locks."""

    kind: str
    by: str

    def __str__(self) -> str:
        return f"{self.kind} by {self.by}"


@dataclass(frozen=True)
class ActiveChange:
    """The active input changed from `previous` to `current` (None = idle); `brake`: publish one zero."""

    previous: str | None
    current: str | None
    brake: bool


class Arbiter:
    """twist_mux's decision over `inputs` and `locks`, plus the mixture at `mixture_priority` (None: none)."""

    def __init__(
        self,
        inputs: Sequence[Source],
        locks: Sequence[Source],
        mixture_priority: int | None = None,
        zero_on_lock: bool = False,
    ) -> None:
        for kind, sources in (("input", inputs), ("lock", locks)):
            names = [s.name for s in sources]
            if len(set(names)) != len(names):
                raise ValueError(f"{kind} names must be unique, got {names}")
        if mixture_priority is not None:
            if MIXTURE in {s.name for s in inputs}:
                raise ValueError(f"an input may not be called {MIXTURE!r}: that is the learned mixture's name")
            if not 1 <= mixture_priority <= MAX_PRIORITY:
                raise ValueError(f"mixture_priority must be in [1, {MAX_PRIORITY}] (0 never wins): {mixture_priority}")
        self.inputs = sorted(inputs, key=lambda s: s.name)
        self._by_name = {s.name: s for s in self.inputs}
        self.locks = sorted(locks, key=lambda s: s.name)
        self.mixture_priority = mixture_priority
        self.zero_on_lock = zero_on_lock
        self._heard: dict[str, float | None] = {s.name: None for s in self.inputs}
        self._lock_heard: dict[str, float | None] = {s.name: None for s in self.locks}
        self._lock_value: dict[str, bool] = {s.name: False for s in self.locks}
        self.active: str | None = None

    # --- messages -------------------------------------------------------------
    def on_input(self, name: str, now: float, mixture_fresh: bool = False) -> bool:
        """A message from input `name` arrived: True if it is to be forwarded (the input wins)."""
        self._heard[name] = now
        return self.winner(now, mixture_fresh) == name

    def on_lock(self, name: str, engaged: bool, now: float) -> None:
        self._lock_value[name] = engaged
        self._lock_heard[name] = now

    # --- state ----------------------------------------------------------------
    @staticmethod
    def _expired(source: Source, heard: float | None, now: float) -> bool:
        return source.timeout > 0 and (heard is None or now - heard > source.timeout)

    def lock_engaged(self, lock: Source, now: float) -> bool:
        return self._lock_value[lock.name] or self._expired(lock, self._lock_heard[lock.name], now)

    def engaged_locks(self, now: float) -> list[Source]:
        return [lock for lock in self.locks if self.lock_engaged(lock, now)]

    def lock_priority(self, now: float) -> int:
        return max((lock.clamped_priority for lock in self.engaged_locks(now)), default=0)

    def masked(self, name: str, now: float, mixture_fresh: bool = False) -> bool:
        """twist_mux's isMasked: expired, or below the lock priority."""
        lock_priority = self.lock_priority(now)
        if name == MIXTURE:
            return not mixture_fresh or self.mixture_priority < lock_priority
        source = self._by_name[name]
        return self._expired(source, self._heard[name], now) or source.clamped_priority < lock_priority

    def winner(self, now: float, mixture_fresh: bool = False) -> str | None:
        """The input whose messages are forwarded now; None when none is eligible."""
        return self._winner(now, mixture_fresh, self.lock_priority(now))

    def _winner(self, now: float, mixture_fresh: bool, lock_priority: int) -> str | None:
        best, best_priority = None, 0
        for source in self.inputs:
            priority = source.clamped_priority
            unmasked = not self._expired(source, self._heard[source.name], now) and priority >= lock_priority
            if unmasked and priority > best_priority:
                best, best_priority = source.name, priority
        mixture = self.mixture_priority
        if mixture is not None and mixture_fresh and mixture >= lock_priority and mixture > best_priority:
            best = MIXTURE
        return best

    def mixture_hold(self, now: float, mixture_fresh: bool) -> Hold | None:
        """None while the mixture may forward (or has nothing to forward); else who holds it off."""
        if self.mixture_priority is None:
            return None
        lock_priority = self.lock_priority(now)
        if self.mixture_priority < lock_priority:
            masking = [lock.name for lock in self.engaged_locks(now) if lock.clamped_priority > self.mixture_priority]
            return Hold("masked", ",".join(masking))
        winner = self._winner(now, mixture_fresh, lock_priority)
        if winner is None or winner == MIXTURE:
            return None
        return Hold("overridden", winner)

    def refresh(self, now: float, mixture_fresh: bool = False) -> ActiveChange | None:
        """Recompute the active input; the change since the last call, if any."""
        lock_priority = self.lock_priority(now)
        current = self._winner(now, mixture_fresh, lock_priority)
        previous = self.active
        if current == previous:
            return None
        self.active = current
        brake = self.zero_on_lock and previous is not None and self._priority_of(previous) < lock_priority
        return ActiveChange(previous, current, brake)

    def _priority_of(self, name: str) -> int:
        return self.mixture_priority if name == MIXTURE else self._by_name[name].clamped_priority
