"""The softmax mixture over M base controllers, pi_theta = softmax(theta).

Symbols of the paper: theta (one weight per controller), pi_theta(m), the
score psi_theta(m) = grad log pi_theta(m) = e_m - pi_theta and the Fisher
information F(theta) = E_m[psi psi^T] = diag(pi) - pi pi^T.
"""

from __future__ import annotations

import math

import numpy as np


def softmax(theta: np.ndarray) -> np.ndarray:
    """Probabilities pi_theta; shifted by max(theta) so large weights cannot overflow."""
    z = np.exp(theta - np.max(theta))
    return z / z.sum()


INVALID, ZERO = "invalid", "zero"  # sampling_problem's answers


def sampling_problem(probs: np.ndarray, available: np.ndarray) -> str | None:
    """Why pi cannot be sampled over the available controllers, or None when it can.

    INVALID: an entry is NaN, infinite or negative (a diverged theta); ZERO: no available controller
    has a positive probability (a one-hot or fixed pi whose controllers are all unavailable, or a
    softmax that underflowed to 0 for each of them). The mixer then forwards nothing.
    """
    # plain Python over a few entries: asked on every tick and every arbitration check (numpy's per-call
    # overhead measured 10x this)
    values = probs.tolist() if isinstance(probs, np.ndarray) else probs
    mask = available.tolist() if isinstance(available, np.ndarray) else available
    some = False
    for p, usable in zip(values, mask, strict=True):
        if not 0.0 <= p < math.inf:  # NaN fails every comparison
            return INVALID
        some = some or (usable and p > 0.0)
    return None if some else ZERO


def restricted_probabilities(probs: np.ndarray, available: np.ndarray) -> np.ndarray:
    """pi renormalised over the available (fresh) controllers; zeros elsewhere.

    This is the softmax of theta restricted to the available set, so its score
    is still e_m - p with p the restricted probabilities. ValueError when nothing available has a
    positive probability (sampling_problem says so without raising).
    """
    p = np.where(available, probs, 0.0)
    total = p.sum()
    if total <= 0.0:
        raise ValueError("no controller is available")
    return p / total


def score(index: int, probs: np.ndarray) -> np.ndarray:
    """psi(m) = e_m - pi: the gradient of log pi_theta(m) with respect to theta."""
    psi = -np.asarray(probs, dtype=float).copy()
    psi[index] += 1.0
    return psi


def fisher_information(probs: np.ndarray) -> np.ndarray:
    """Exact F(theta) = diag(pi) - pi pi^T (the expectation of psi psi^T over m ~ pi)."""
    p = np.asarray(probs, dtype=float)
    return np.diag(p) - np.outer(p, p)


def sample(probs: np.ndarray, uniform: float) -> int:
    """Index m with P(m) = probs[m], from one uniform draw in [0, 1).

    Taking the uniform as an argument keeps the caller's RNG the only source of
    randomness, so a checkpointed RNG state replays the same choices. ValueError for a NaN, negative
    or infinite entry (a NaN theta's softmax): every comparison with NaN is false, and the loop
    would otherwise pick the last controller forever.
    """
    values = probs.tolist() if isinstance(probs, np.ndarray) else [float(p) for p in probs]
    for p in values:
        if not 0.0 <= p < math.inf:  # NaN fails every comparison
            raise ValueError(f"cannot sample from probabilities {values}")
    cumulative = 0.0
    last = 0
    for index, p in enumerate(values):
        if p <= 0.0:
            continue
        cumulative += p
        last = index
        if uniform < cumulative:
            return index
    return last  # rounding left uniform above the total: take the last possible one
