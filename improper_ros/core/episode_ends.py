"""One episode ending per step from a simulator's two flags, `done` and `truncated`.

An episodic simulator publishes both per step: done when the step ended the episode (a fall or
the step limit) and truncated when the ending was the step limit's cut, so the state it left
still has a value to bootstrap from. Each topic is delivered in order, but the two in any order
relative to each other: the k-th done flag belongs with the k-th truncated flag.
"""

from __future__ import annotations

from collections import deque


class EpisodeEndPairing:
    """Pairs the k-th done flag with the k-th truncated flag, first-in first-out."""

    def __init__(self, max_pending: int = 64) -> None:
        # bounded: a truncated topic nobody publishes must not grow the done flags without end
        self._done: deque[bool] = deque(maxlen=max_pending)
        self._truncated: deque[bool] = deque(maxlen=max_pending)

    def on_done(self, done: bool) -> list[tuple[bool, bool]]:
        """A done flag; returns the (done, truncated) pairs it completed."""
        self._done.append(bool(done))
        return self._pairs()

    def on_truncated(self, truncated: bool) -> list[tuple[bool, bool]]:
        """A truncated flag; returns the (done, truncated) pairs it completed."""
        self._truncated.append(bool(truncated))
        return self._pairs()

    def _pairs(self) -> list[tuple[bool, bool]]:
        pairs = []
        while self._done and self._truncated:
            truncated = self._truncated.popleft()
            pairs.append((self._done.popleft() or truncated, truncated))
        return pairs
