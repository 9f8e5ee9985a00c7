"""What every mixture learner offers, so nodes and experiments can swap them.

A learner owns theta (and whatever it estimates); it never samples. The caller
samples a controller from probabilities() (possibly restricted to the fresh
controllers) and reports back, one tick at a time, what happened.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np


class Learner(Protocol):
    def probabilities(self) -> np.ndarray:
        """The mixture the caller should sample the next controller from."""

    def observe(
        self,
        state: np.ndarray,
        controller: int,
        reward: float,
        next_state: np.ndarray,
        probs_used: np.ndarray | None = None,
        done: bool = False,
    ) -> None:
        """One transition (s_t, m_t, r_t, s_{t+1}).

        probs_used are the probabilities m_t was actually drawn from (the
        renormalised ones when some controllers were stale); None means
        probabilities(). done marks the end of an episode: next_state is the
        last state of it, and the next transition starts afresh.
        """

    def state_dict(self) -> dict[str, Any]:
        """Everything that must survive a restart, as plain python/lists."""

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what state_dict() returned."""
