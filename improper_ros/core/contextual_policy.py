"""The contextual mixture pi_Theta(m | s) = softmax(Theta f(s)) and its score, for core.acil.ACIL.

Theta (M x d) is kept flat, row-major (Theta[m, j] at m * d + j), so ACIL's actor step, the NAC
Fisher, the add-ons and checkpoints all see one vector of M * d weights, as they see theta of a
stationary mixture. The score of a softmax of linear logits is
psi(s, m) = grad_Theta log pi_Theta(m | s) = (e_m - pi_Theta(. | s)) (x) f(s),
the stationary score e_m - pi scaled by every feature; the NAC Fisher
F = (1/B) sum psi psi^T is then over the M * d coordinates, with the same lambda.

Every add-on of core.acil_addons applies unchanged, none needs excluding: nlms and quadratic act on
the critic, which a contextual policy leaves as it is; td_standardise rescales the TD errors, whatever
multiplies them; whole_cycle scores the critic phase's rows, drawn from the same Theta_t, with their own
states; kesten keeps one sign-agreement gain per coordinate of Theta (M * d gains) and trust_region
bounds each of Theta's M * d coordinates per step, so both act per weight as they do on theta.
What does not apply is a learner: SPGE and EXP3 (and the fixed mixture) stay stationary and refuse a
contextual policy (core.learners.refuse_contextual).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from improper_ros.core.mixture import softmax
from improper_ros.core.policy_features import make_policy_features, policy_feature_dim


class ContextualPolicy:
    """f(s), pi_Theta(. | s) and psi(s, m) for M controllers and states of size state_dim."""

    def __init__(self, spec: str, scale: float, num_controllers: int, state_dim: int) -> None:
        self.features = make_policy_features(spec, state_dim, scale)
        self.dim = policy_feature_dim(spec, state_dim)  # d
        self.state_dim = state_dim
        self.num_controllers = num_controllers
        self._theta_seen: np.ndarray | None = None
        self._matrix = np.zeros((num_controllers, self.dim))

    def initial_theta(self, theta_init: Sequence[float] | None) -> np.ndarray:
        """Theta_0 (flat): M numbers are its bias column (the rest 0: softmax(theta_init) in every state),
        M * d numbers the whole of it; None: bias column (1, ..., 1) as the paper's theta_0."""
        m, d = self.num_controllers, self.dim
        given = np.ones(m) if theta_init is None else np.asarray(theta_init, dtype=float).ravel()
        if given.size == m:
            theta = np.zeros((m, d))
            theta[:, 0] = given
        elif given.size == m * d:
            theta = given.reshape(m, d)
        else:
            raise ValueError(f"theta_init must be {m} (the bias column) or {m * d} (all of Theta, {m} x {d}) "
                             f"finite numbers, got {theta_init!r}")
        if not np.all(np.isfinite(theta)):
            raise ValueError(f"theta_init must be finite, got {theta_init!r}")
        return theta.ravel()

    def probabilities(self, theta: np.ndarray, state: np.ndarray) -> np.ndarray:
        """pi_Theta(. | s) = softmax(Theta f(s))."""
        state = np.asarray(state, dtype=float)
        if state.shape != (self.state_dim,):
            raise ValueError(f"the state has {state.size} values, the policy features expect {self.state_dim}")
        if theta is not self._theta_seen:
            # the learner replaces theta at an actor step, never edits it: reshape once per step, not per tick
            self._theta_seen, self._matrix = theta, theta.reshape(self.num_controllers, self.dim)
        return softmax(self._matrix @ self.features(state[None, :])[0])

    def score(self, stationary_score: np.ndarray, states: Sequence[np.ndarray]) -> np.ndarray:
        """psi(s, m) = (e_m - pi(. | s)) (x) f(s) per row, from the rows' e_m - pi (B x M) -> B x (M * d)."""
        f = self.features(np.asarray(states, dtype=float))
        return (stationary_score[:, :, None] * f[:, None, :]).reshape(len(f), -1)
