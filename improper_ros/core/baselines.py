"""Baseline mixture learners to compare ACIL against (all implement Learner).

- FixedMixture: a given pi, never learns (also the `fixed` algorithm of the mixer)
- Exp3: adversarial-bandit Hedge over the controllers with bandit feedback
  (Auer et al. 2002): importance-weighted reward estimates, gamma-mixed with uniform
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from improper_ros.core.checkpoint_schema import check_exp3_state, check_fixed_state
from improper_ros.core.learner import WithoutCritic
from improper_ros.core.mixture import softmax


def check_probabilities(probabilities: Any, num_controllers: int) -> np.ndarray:
    """A valid probability vector of the right size, or ValueError saying why not."""
    p = np.asarray(probabilities, dtype=float)
    if p.shape != (num_controllers,):
        raise ValueError(f"need {num_controllers} probabilities, got {p.size}")
    if not np.all(np.isfinite(p)) or np.any(p < 0):
        raise ValueError("probabilities must be finite and non-negative")
    if abs(p.sum() - 1.0) > 1e-6:
        raise ValueError(f"probabilities must sum to 1, they sum to {p.sum():.6g}")
    return p / p.sum()


class FixedMixture(WithoutCritic):
    """pi held constant."""

    def __init__(self, probabilities: Any, num_controllers: int) -> None:
        self._probs = check_probabilities(probabilities, num_controllers)
        self.steps = 0

    @property
    def theta(self) -> np.ndarray:
        return np.log(np.maximum(self._probs, 1e-300))  # softmax(theta) = pi, also with zeros in pi

    def probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        return self._probs

    def output_probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        return self._probs

    def observe(self, state, controller, reward, next_state, probs_used=None, done=False,
                truncated=False) -> None:
        self.steps += 1

    def resize(self, theta: Any) -> None:
        self._probs = softmax(np.asarray(theta, dtype=float))

    def stats(self) -> dict[str, float]:
        return {"steps": float(self.steps)}

    def state_dict(self) -> dict[str, Any]:
        return {"probabilities": self._probs.tolist(), "steps": self.steps}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        check_fixed_state(state, self._probs.size)
        try:
            probs, steps = state["probabilities"], int(state["steps"])
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f"not a fixed-mixture checkpoint: {error!r}") from None
        self._probs, self.steps = check_probabilities(probs, self._probs.size), steps


@dataclass
class Exp3State:
    log_weights: list[float]
    steps: int = 0


class Exp3(WithoutCritic):
    """EXP3 with rewards mapped to [0, 1] by a running min/max (bandit feedback only)."""

    def __init__(self, num_controllers: int, learning_rate: float = 0.01, exploration: float = 0.05,
                 log_weights: list[float] | None = None) -> None:
        if not 0.0 < exploration <= 1.0:
            raise ValueError("exploration must be in (0, 1]")
        if learning_rate <= 0:
            raise ValueError("learning_rate must be positive")
        self.num_controllers = num_controllers
        self.learning_rate = learning_rate
        self.exploration = exploration
        self.log_weights = np.zeros(num_controllers) if log_weights is None else np.asarray(log_weights, float)
        if self.log_weights.shape != (num_controllers,):
            raise ValueError(f"EXP3 needs {num_controllers} log-weights, got {self.log_weights.size}")
        self.steps = 0
        self._low, self._high = np.inf, -np.inf

    @property
    def theta(self) -> np.ndarray:
        return self.log_weights.copy()

    def probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        return (1 - self.exploration) * softmax(self.log_weights) + self.exploration / self.num_controllers

    def output_probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        return self.probabilities()

    def resize(self, theta: Any) -> None:
        self.log_weights = np.asarray(theta, dtype=float).copy()
        self.num_controllers = self.log_weights.size

    def stats(self) -> dict[str, float]:
        return {"steps": float(self.steps)}

    def observe(self, state, controller, reward, next_state, probs_used=None, done=False,
                truncated=False) -> None:
        probs = self.probabilities() if probs_used is None else np.asarray(probs_used)
        self._low, self._high = min(self._low, reward), max(self._high, reward)
        span = self._high - self._low
        scaled = 0.5 if span <= 0 else (reward - self._low) / span
        self.log_weights[controller] += self.learning_rate * scaled / max(probs[controller], 1e-12)
        self.log_weights -= self.log_weights.max()
        self.steps += 1

    def state_dict(self) -> dict[str, Any]:
        return asdict(Exp3State(self.log_weights.tolist(), self.steps)) | {"low": self._low, "high": self._high}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        check_exp3_state(state, self.num_controllers)
        try:
            weights = np.asarray(state["log_weights"], dtype=float)
            steps, low, high = int(state["steps"]), float(state["low"]), float(state["high"])
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f"not an EXP3 checkpoint: {error!r}") from None
        if weights.shape != (self.num_controllers,):
            raise ValueError(f"checkpoint is for {weights.size} controllers, this learner has {self.num_controllers}")
        self.log_weights, self.steps, self._low, self._high = weights, steps, low, high
