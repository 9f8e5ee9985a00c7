"""Policy features f(s) of a contextual mixture pi_Theta(m | s) = softmax(Theta f(s)), Theta of shape M x d.

These are the actor's features, distinct from the critic's phi (core.features): f(s) decides
which controller to trust where, phi(s) values states. With x = s / policy_feature_scale:

- none: f = [1] (d = 1), the paper's stationary mixture pi_theta = softmax(theta)
- bias_state: f = [1, x] (d = 1 + n)
- bias_quadratic: f = [1, x, upper triangle of x x^T] (d = 1 + n + n (n + 1) / 2)
- fields:i,j,...: f = [1, x_i, x_j, ...], the bias and the named state fields only (0-based)

The leading 1 keeps the stationary mixture inside every class: Theta = [theta, 0] is softmax(theta)
in every state, which is also where a contextual learner starts (core.contextual_policy).
"""

from __future__ import annotations

import numpy as np

from improper_ros.core.features import FeatureMap

POLICY_FEATURE_KINDS = ("none", "bias_state", "bias_quadratic", "fields:<i>,<j>,...")
STATIONARY = "none"


def parse_fields(spec: str) -> tuple[int, ...]:
    """The state indices of a `fields:i,j,...` spec (ValueError for anything else)."""
    try:
        fields = tuple(int(i) for i in spec.removeprefix("fields:").split(","))
    except ValueError:
        raise ValueError(f"policy_features {spec!r}: expected fields:<i>,<j>,... with 0-based state indices") from None
    if any(i < 0 for i in fields) or len(set(fields)) != len(fields):
        raise ValueError(f"policy_features {spec!r}: the state indices must be distinct and non-negative")
    return fields


def check_policy_features(spec: str) -> None:
    """ValueError naming the choices when `spec` is no policy feature kind (state size not yet known)."""
    if spec in ("none", "bias_state", "bias_quadratic"):
        return
    if isinstance(spec, str) and spec.startswith("fields:"):
        parse_fields(spec)
        return
    raise ValueError(f"policy_features must be one of {', '.join(POLICY_FEATURE_KINDS)}, got {spec!r}")


def make_policy_features(spec: str, state_dim: int, scale: float) -> FeatureMap:
    """f for a batch of states (rows) of size state_dim; ValueError for a field outside the state."""
    check_policy_features(spec)
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"policy_feature_scale must be a positive finite number, got {scale!r}")
    if spec == "none":
        return lambda states: np.ones((np.asarray(states).shape[0], 1))
    if spec == "bias_state":
        columns = np.arange(state_dim)
    elif spec == "bias_quadratic":
        columns = np.arange(state_dim)
        rows, cols = np.triu_indices(state_dim)

        def bias_quadratic(states: np.ndarray) -> np.ndarray:
            x = np.asarray(states, dtype=float) / scale
            return np.hstack([np.ones((x.shape[0], 1)), x, x[:, rows] * x[:, cols]])
        return bias_quadratic
    else:
        columns = np.array(parse_fields(spec))
        if columns.max() >= state_dim:
            raise ValueError(f"policy_features {spec!r} names field {int(columns.max())}, "
                             f"but the state has {state_dim} (0..{state_dim - 1})")

    def bias_linear(states: np.ndarray) -> np.ndarray:
        x = np.asarray(states, dtype=float)[:, columns] / scale
        return np.hstack([np.ones((x.shape[0], 1)), x])
    return bias_linear


def policy_feature_dim(spec: str, state_dim: int) -> int:
    """d, the length of f(s)."""
    check_policy_features(spec)
    if spec == "none":
        return 1
    if spec == "bias_state":
        return 1 + state_dim
    if spec == "bias_quadratic":
        return 1 + state_dim + state_dim * (state_dim + 1) // 2
    return 1 + len(parse_fields(spec))
