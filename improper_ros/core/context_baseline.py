"""A baseline of the reward from context fields: what the place or the time adds, fitted and taken out.

Context fields are state fields the controllers do not move (a course's curvature ahead: where on
the course the robot is; a day's arrival rate). Much of a block's reward is theirs: the same
mixture scores worse on the chicane's S than on a straight. b(s) = w^T f(s) is fitted by least
squares to every tick's reward, with features of the fields' recent history

    f(s_t) = [1, e_tau(|x_i|) for tau in ABS_TIMES, e_tau(x_i) for tau in SIGNED_TIMES, for each field i],
    e_tau(y)_t = e_tau(y)_{t-1} + (y_t - e_tau(y)_{t-1}) / tau      (exponential averages over tau ticks)

(the error at a place follows the bends behind the robot, not only the one ahead). The fit forgets
old ticks at FORGETTING per tick and is ridge-regularised by RIDGE: A = sum f f^T, c = sum r f,
w = (A + RIDGE I)^-1 c. A block learner scores a block by mean(r) - mean(f)^T w with the same w for
both blocks of a pair: a control variate. It cannot bias the comparison of two mixtures (both see
the same course and the same w); it only takes out what the place adds to each block.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

ABS_TIMES = (1.0, 5.0, 10.0, 20.0, 40.0, 80.0)  # ticks
SIGNED_TIMES = (5.0, 20.0, 80.0)
FORGETTING = 1e-4  # per tick: the fit's memory is about 10,000 ticks
RIDGE = 1e-3


class ContextBaseline:
    """f(s) of the context fields' histories and the least-squares fit of the reward on it."""

    def __init__(self, fields: Sequence[int], state_dim: int | None = None) -> None:
        self.fields = [int(i) for i in fields]
        if not self.fields or len(set(self.fields)) != len(self.fields) or min(self.fields) < 0:
            raise ValueError(f"context fields must be distinct state indices >= 0, got {list(fields)!r}")
        if state_dim is not None and max(self.fields) >= state_dim:
            raise ValueError(f"context field {max(self.fields)} is beyond the state's {state_dim} values")
        self.times = np.array(ABS_TIMES + SIGNED_TIMES)
        self.signed = np.array([False] * len(ABS_TIMES) + [True] * len(SIGNED_TIMES))
        self.dim = 1 + len(self.fields) * len(self.times)
        self.averages: np.ndarray | None = None  # fields x times, None before the first state
        self.gram = np.zeros((self.dim, self.dim))
        self.moment = np.zeros(self.dim)

    def features(self, state: np.ndarray) -> np.ndarray:
        """f(s_t): advances the histories by this tick's state (call once per tick, in order)."""
        x = np.asarray(state, dtype=float)[self.fields]
        values = np.where(self.signed[None, :], x[:, None], np.abs(x)[:, None])
        if self.averages is None:
            self.averages = values.copy()
        else:
            self.averages += (values - self.averages) / self.times[None, :]
        return np.concatenate([[1.0], self.averages.ravel()])

    def fit(self, features: np.ndarray, reward: float) -> None:
        self.gram *= 1.0 - FORGETTING
        self.moment *= 1.0 - FORGETTING
        self.gram += np.outer(features, features)
        self.moment += float(reward) * features

    def weights(self) -> np.ndarray:
        return np.linalg.solve(self.gram + RIDGE * np.eye(self.dim), self.moment)

    def state_dict(self) -> dict[str, Any]:
        return {"averages": None if self.averages is None else self.averages.tolist(),
                "gram": self.gram.tolist(), "moment": self.moment.tolist()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore state_dict(); ValueError (nothing changed) if the shapes are another baseline's."""
        gram, moment = np.asarray(state["gram"], dtype=float), np.asarray(state["moment"], dtype=float)
        averages = None if state["averages"] is None else np.asarray(state["averages"], dtype=float)
        shapes = (gram.shape == (self.dim, self.dim), moment.shape == (self.dim,),
                  averages is None or averages.shape == (len(self.fields), len(self.times)))
        if not all(shapes):
            raise ValueError(f"the context baseline in the checkpoint is not one of {len(self.fields)} fields")
        self.gram, self.moment, self.averages = gram, moment, averages
