"""Critic features phi(s) for the linear value function V_w(s) = phi(s)^T w.

All maps work on a batch of states (rows) at once, because the learner
computes features once per critic or actor batch, not once per tick.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

FeatureMap = Callable[[np.ndarray], np.ndarray]

FEATURE_KINDS = ("identity", "buffer_scaled", "scaled", "quadratic", "bias")


def make_features(kind: str, state_dim: int, scale: float | np.ndarray = 1.0) -> FeatureMap:
    """Build phi for states of size state_dim.

    - identity: phi(s) = s, the appendix's "phi(s) = s" read literally
    - buffer_scaled: phi(s) = s / scale with scale = the queue buffer (1000 in the paper): the
      appendix's buffer "used to normalize ||phi(s)||_2", the reading the theorems need
      (sup ||phi|| <= 1 holds whenever the total backlog is at most the buffer)
    - scaled: phi(s) = s / scale, the same map for any scale
    - bias: phi(s) = [s / scale, 1]
    - quadratic: phi(s) = [upper triangle of x x^T, x, 1] with x = s / scale;
      exact for the value of a linear system under a mixture of linear gains.
    """
    scale_arr = np.asarray(scale, dtype=float)
    if scale_arr.size not in (1, state_dim):
        raise ValueError(f"feature_scale needs 1 or {state_dim} values (one per state dimension), got {scale_arr.size}")
    scale_arr = np.broadcast_to(scale_arr.reshape(-1) if scale_arr.size > 1 else scale_arr.reshape(()),
                                (state_dim,)).copy()
    if np.any(scale_arr <= 0) or not np.all(np.isfinite(scale_arr)):
        raise ValueError(f"feature_scale must be positive and finite, got {scale!r}")
    if kind == "identity":
        return lambda states: np.asarray(states, dtype=float)
    if kind in ("buffer_scaled", "scaled"):
        return lambda states: np.asarray(states, dtype=float) / scale_arr
    if kind == "bias":
        def bias(states: np.ndarray) -> np.ndarray:
            x = np.asarray(states, dtype=float) / scale_arr
            return np.hstack([x, np.ones((x.shape[0], 1))])
        return bias
    if kind == "quadratic":
        rows, cols = np.triu_indices(state_dim)  # once, not per batch

        def quadratic(states: np.ndarray) -> np.ndarray:
            x = np.asarray(states, dtype=float) / scale_arr
            return np.hstack([x[:, rows] * x[:, cols], x, np.ones((x.shape[0], 1))])
        return quadratic
    raise ValueError(f"unknown features {kind!r}; expected one of {', '.join(FEATURE_KINDS)}")


def feature_dim(kind: str, state_dim: int) -> int:
    """Length of phi(s) for the given kind."""
    if kind in ("identity", "buffer_scaled", "scaled"):
        return state_dim
    if kind == "bias":
        return state_dim + 1
    if kind == "quadratic":
        return state_dim * (state_dim + 1) // 2 + state_dim + 1
    raise ValueError(f"unknown features {kind!r}; expected one of {', '.join(FEATURE_KINDS)}")
