"""What every mixture learner offers, so nodes and experiments can swap them without probing.

A learner owns theta (and whatever it estimates); it never samples. The caller
samples a controller from probabilities() (possibly restricted to the fresh
controllers) and reports back, one tick at a time, what happened.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np


class Learner(Protocol):
    """ACIL, SPGE, EXP3 and the fixed mixture all implement this (core.learners builds them by name)."""

    @property
    def theta(self) -> np.ndarray:
        """The softmax weights of the mixture being learned: pi = softmax(theta) (a copy).

        A contextual ACIL (policy_features other than none) holds Theta (M x d) flat, row-major.
        """

    def probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        """The mixture the caller should sample the next controller from in `state`.

        Stationary learners ignore the state; a contextual one gives pi_Theta(. | state), and for
        None the mixture at the latest next state it observed.
        """

    def output_probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        """The algorithm's answer so far: what it would return if stopped now (in `state`, as probabilities).

        ACIL as in the paper: pi of a uniformly drawn iterate theta_T^ (or the last one,
        by option); SPGE: pi_theta without its exploration perturbation.
        """

    def critic_weights(self) -> np.ndarray | None:
        """The critic's weights w (a copy), or None for a learner without a critic."""

    def set_critic_weights(self, weights: np.ndarray) -> None:
        """Take over a critic of the same shape (the critic values states, not controllers)."""

    def restart_probability(self) -> float:
        """Probability that the coming transition's next state should be drawn from rho.

        An in-process driver that can reset its environment honours it (ACIL's actor
        phase samples s' ~ P_bar = gamma P + (1 - gamma) rho; SPGE starts every rollout
        from s_0 ~ mu); a continuing system (a robot, the ROS graph) cannot, and ignores it.
        """

    def observe(
        self,
        state: np.ndarray,
        controller: int,
        reward: float,
        next_state: np.ndarray,
        probs_used: np.ndarray | None = None,
        done: bool = False,
        truncated: bool = False,
    ) -> None:
        """One transition (s_t, m_t, r_t, s_{t+1}).

        probs_used are the probabilities m_t was actually drawn from (the
        renormalised ones when some controllers were stale); None means
        probabilities(). done marks the end of an episode: next_state is the
        last state of it, and the next transition starts afresh. truncated says
        the episode was cut (a time limit), not ended in a terminal state:
        next_state still has a value, so a learner bootstraps through it
        (truncated implies done). The episode terminated when done and not truncated: a caller
        whose step both terminated and was cut passes truncated=False (termination wins).
        """

    def resize(self, theta: Sequence[float]) -> None:
        """Continue over len(theta) controllers from these weights (controllers added or removed).

        What does not depend on the controllers (the critic, counters) is kept; transitions
        in flight refer to the old indices and are dropped.
        """

    def stats(self) -> dict[str, float]:
        """Numbers for diagnostics and the mixer/learning topic (steps, updates, TD scale, ...)."""

    def state_dict(self) -> dict[str, Any]:
        """Everything that must survive a restart, as plain python/lists."""

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what state_dict() returned; ValueError (nothing changed) if it is another learner's."""


class WithoutCritic:
    """The protocol's critic and restart parts for learners that have neither (EXP3, fixed, SPGE's critic)."""

    def critic_weights(self) -> None:
        return None

    def set_critic_weights(self, weights: np.ndarray) -> None:
        raise ValueError(f"{type(self).__name__} has no critic")

    def restart_probability(self) -> float:
        return 0.0


def whole_number(value: object, low: int) -> bool:
    """A whole number >= low given as a (numpy) int or float, not a bool: a learner setting that counts."""
    return not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating)) and \
        float(value).is_integer() and value >= low


def check_theta_init(theta_init: Sequence[float] | None, num_controllers: int) -> None:
    """ValueError unless theta_init is None or num_controllers finite numbers."""
    if theta_init is None:
        return
    theta = np.asarray(theta_init, dtype=float)
    if theta.shape != (num_controllers,) or not np.all(np.isfinite(theta)):
        raise ValueError(f"theta_init must be {num_controllers} finite numbers, got {theta_init!r}")


def check_fingerprint(mine: dict[str, Any], saved: dict[str, Any]) -> None:
    """ValueError naming every field of a checkpoint's fingerprint that differs from this learner's."""
    differs = [f"{key} {saved.get(key)!r} (this learner: {value!r})" for key, value in mine.items()
               if saved.get(key) != value]
    if differs:
        raise ValueError("checkpoint is for another learner: " + "; ".join(differs))
