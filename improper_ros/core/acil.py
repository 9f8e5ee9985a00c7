"""ACIL: Actor-Critic based Improper Learning (Algorithms 2 and 3 of the paper).

Symbols: theta (mixture weights), pi_theta = softmax(theta), psi(m) = e_m - pi,
phi(s) critic features, w critic weights, V_w(s) = phi(s)^T w, TD error
E_w(s, m, s') = r + gamma phi(s')^T w - phi(s)^T w, alpha actor step size,
beta critic step size, lambda Fisher regularisation, gamma discount,
B actor batch, H critic batch, T_c critic iterations per actor step,
F = (1/B) sum psi psi^T the empirical Fisher.

The paper's loop is written as an online state machine: each call to
observe() feeds one transition of a single trajectory. A cycle is

  critic phase: T_c batches of H transitions; after each batch
                w <- w + beta/H sum E_w(s, m, s') phi(s)        (Alg. 3)
  actor phase:  B transitions with w frozen; then
                AC:  theta <- theta + alpha/B sum E_w psi(m)
                NAC: theta <- theta + (F + lambda I)^-1 alpha/B sum E_w psi(m)

`variant="paper"` is exactly that update (empirical F, plain TD(0) critic,
the actor sees only its own B transitions). `variant="robust"` (the default)
deviates as follows; none moves the fixed point of the actor (E[E_w psi] = 0):

- normalised critic step (NLMS): the batch step is divided by the batch's
  mean ||phi(s)||^2, so a growing queue cannot blow the critic up;
- the actor batch is the whole cycle: the critic phase's T_c*H transitions
  were drawn from the same pi as the actor phase's B, so they are scored too
  (with the w reached at the end of the cycle). With the defaults that is 100
  transitions per actor step instead of 50, for free; w being fitted on part
  of them is a small bias we measured as harmless;
- standardised TD errors in the actor batch: E_w is centred and divided by
  its batch standard deviation, making alpha a step in theta-space whatever
  the reward scale, and the centring acts as a baseline;
- sign-agreement step-size gains (Kesten's rule, made two-sided so it can
  track, per coordinate as in Rprop): each theta_m's step is multiplied by a
  gain in [min_gain, 1], times 1.2 when two consecutive actor steps move
  theta_m the same way (still far from the optimum, or the optimum moved) and
  times 0.7 when they disagree (noise around the optimum). Under pure noise
  log(gain) then drifts down by only ~0.09 per step, so the mixture averages
  ~10-30 noisy steps before it settles; the earlier 1.5/0.5 collapsed in ~7
  and froze the mixture at a random offset of ~0.02, which near-critical
  queues (rho = 0.8) pay for with 3-10% more backlog;
- trust region: no coordinate of theta moves more than 0.15 per actor step.
  The natural step can reach alpha/lambda = 10 when pi is skewed, and one jump
  into an unstable mixture builds a backlog that takes thousands of slots to
  drain; with the gain at 1, 0.15/step still crosses the simplex in tens of
  steps, well inside the convergence budget.

Defaults (quadratic features, T_c = 2) were chosen on the 2-queue system with
{serve:0, serve:1}: quadratic phi makes V_w able to represent the convex
backlog cost, which sharpened the final mixture; T_c = 2 with warm-started w
leaves more of each cycle to the actor. See test/test_queue_learning_*.py
for what they achieve.

Both variants warm-start w from the previous cycle (the paper re-initialises
w_0 but does not say to what; warm starting is what makes short critic phases
work). Neither restarts the chain to rho: transitions come from one trajectory.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from improper_ros.core.features import feature_dim, make_features
from improper_ros.core.mixture import softmax

ALGORITHMS = ("nac", "ac")
VARIANTS = ("robust", "paper")


@dataclass
class ACILConfig:
    algorithm: str = "nac"
    variant: str = "robust"
    actor_step_size: float = 1.0  # alpha
    critic_step_size: float = 0.5  # beta
    fisher_regularization: float = 0.1  # lambda
    discount: float = 0.9  # gamma
    actor_batch: int = 50  # B
    critic_batch: int = 25  # H
    critic_iterations: int = 2  # T_c
    features: str = "quadratic"
    feature_scale: float = 10.0
    theta_init: list[float] | None = None
    min_gain: float = 0.005  # robust only: floor of the sign-agreement step gain

    @classmethod
    def paper(cls, **overrides: Any) -> ACILConfig:
        """The paper's queueing hyperparameters (appendix, 'Choice of hyperparameters')."""
        settings = dict(
            variant="paper", actor_step_size=1e-4, critic_step_size=1e-3,
            fisher_regularization=0.1, discount=0.9, actor_batch=50, critic_batch=30,
            critic_iterations=20, features="identity", feature_scale=1.0,
        )
        settings.update(overrides)
        return cls(**settings)

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        if self.algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {self.algorithm!r}")
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {self.variant!r}")
        for name in ("actor_step_size", "critic_step_size"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        if not (np.isfinite(self.fisher_regularization) and self.fisher_regularization > 0):
            raise ValueError("fisher_regularization must be positive (it keeps F + lambda I invertible)")
        if not 0.0 <= self.discount < 1.0:
            raise ValueError(f"discount must be in [0, 1), got {self.discount!r}")
        if not 0.0 < self.min_gain <= 1.0:
            raise ValueError(f"min_gain must be in (0, 1], got {self.min_gain!r}")
        for name in ("actor_batch", "critic_batch", "critic_iterations"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)!r}")


@dataclass
class ACILState:
    """Everything a restart must restore (checkpointed as asdict)."""

    theta: list[float]
    w: list[float]
    phase: str = "critic"  # "critic" or "actor"
    critic_iteration: int = 0
    batch: list[list[float]] = field(default_factory=list)  # rows: s, m, r, s', p, done
    steps: int = 0
    actor_updates: int = 0
    critic_resets: int = 0
    last_td_scale: float = 0.0
    gain: list[float] = field(default_factory=list)
    last_direction: list[float] = field(default_factory=list)
    cycle: list[list[float]] = field(default_factory=list)  # robust: critic-phase rows kept for the actor


class ACIL:
    """Online ACIL learner over num_controllers controllers (implements Learner)."""

    def __init__(self, config: ACILConfig, num_controllers: int, state_dim: int) -> None:
        config.validate()
        self.config = config
        self.num_controllers = num_controllers
        self.state_dim = state_dim
        self._phi = make_features(config.features, state_dim, config.feature_scale)
        theta = np.ones(num_controllers) if config.theta_init is None else np.asarray(config.theta_init, float)
        if theta.shape != (num_controllers,) or not np.all(np.isfinite(theta)):
            raise ValueError(f"theta_init must be {num_controllers} finite numbers, got {config.theta_init!r}")
        self.theta = theta.copy()
        self.w = np.zeros(feature_dim(config.features, state_dim))
        self._probs = softmax(self.theta)
        self.phase = "critic"
        self.critic_iteration = 0
        self.steps = 0
        self.actor_updates = 0
        self.critic_resets = 0
        self.last_td_scale = 0.0
        self.gain = np.ones(num_controllers)
        self._last_direction = np.zeros(num_controllers)
        self._rows: list[tuple] = []
        self._cycle: list[tuple] = []  # robust: this cycle's critic-phase transitions

    # --- Learner protocol -------------------------------------------------
    def probabilities(self) -> np.ndarray:
        return self._probs

    def observe(
        self,
        state: np.ndarray,
        controller: int,
        reward: float,
        next_state: np.ndarray,
        probs_used: np.ndarray | None = None,
        done: bool = False,
    ) -> None:
        self._rows.append((state, controller, reward, next_state, probs_used, done))
        self.steps += 1
        critic = self.phase == "critic"
        if len(self._rows) != (self.config.critic_batch if critic else self.config.actor_batch):
            return
        # Extreme inputs may overflow inside a batch step; the steps' own guards (critic reset,
        # actor step skipped) decide what to do with a non-finite result, so numpy need not warn.
        with np.errstate(over="ignore", invalid="ignore"):
            if critic:
                self._critic_step()
            else:
                self._actor_step()

    # --- the two updates --------------------------------------------------
    def _td_errors(self, rows: list[tuple] | None = None) -> tuple[np.ndarray, np.ndarray]:
        states, _, rewards, next_states, _, dones = zip(*(self._rows if rows is None else rows), strict=True)
        both = self._phi(np.asarray(states + next_states, dtype=float))  # one feature call for s and s'
        phi, phi_next = both[: len(states)], both[len(states) :]
        bootstrap = self.config.discount * (1.0 - np.asarray(dones, dtype=float))
        td = np.asarray(rewards, dtype=float) + bootstrap * (phi_next @ self.w) - phi @ self.w
        return td, phi

    def _critic_step(self) -> None:
        td, phi = self._td_errors()
        direction = td @ phi / len(td)
        if self.config.variant == "robust":
            direction /= np.mean(np.einsum("ij,ij->i", phi, phi)) + 1e-8
        w = self.w + self.config.critic_step_size * direction
        if not np.all(np.isfinite(w)):
            # divergence guard: a critic that left the floats is worth nothing
            w = np.zeros_like(self.w)
            self.critic_resets += 1
        self.w = w
        if self.config.variant == "robust":
            self._cycle.extend(self._rows)
        self._rows.clear()
        self.critic_iteration += 1
        if self.critic_iteration == self.config.critic_iterations:
            self.phase, self.critic_iteration = "actor", 0

    def _actor_step(self) -> None:
        # robust: the critic phase's transitions were drawn from the same pi, so they
        # serve the actor too (with the final w of the cycle): more data per step
        rows = self._cycle + self._rows if self.config.variant == "robust" else self._rows
        td, _ = self._td_errors(rows)
        probs = self._probs
        psi = -np.array([probs if p is None else p for _, _, _, _, p, _ in rows], dtype=float)
        psi[np.arange(len(rows)), [row[1] for row in rows]] += 1.0
        self.last_td_scale = float(np.std(td))
        if self.config.variant == "robust":
            td = (td - td.mean()) / (td.std() + 1e-8)
        gradient = self.config.actor_step_size * (td @ psi) / len(td)
        if self.config.algorithm == "nac":
            fisher = psi.T @ psi / len(td)
            gradient = np.linalg.solve(fisher + self.config.fisher_regularization * np.eye(len(probs)), gradient)
        if self.config.variant == "robust":
            gradient = self._adapt_gain(gradient)
            # trust region: a jump into an unstable mixture builds a backlog that
            # takes thousands of slots to drain, far more than a slower approach costs
            size = np.abs(gradient).max()
            if size > self._MAX_STEP:
                gradient *= self._MAX_STEP / size
        theta = self.theta + gradient
        theta = theta - theta.max()  # softmax is shift-invariant; keep numbers small
        # checked after the shift: the subtraction itself can overflow to -inf
        if np.all(np.isfinite(theta)):
            self.theta = theta
            self._probs = softmax(self.theta)
            self.actor_updates += 1
        self._rows.clear()
        self._cycle.clear()
        self.phase = "critic"

    _GAIN_UP, _GAIN_DOWN = 1.2, 0.7
    _MAX_STEP = 0.15

    def _adapt_gain(self, step: np.ndarray) -> np.ndarray:
        agreement = np.sign(step * self._last_direction)
        factor = np.where(agreement > 0, self._GAIN_UP, np.where(agreement < 0, self._GAIN_DOWN, 1.0))
        self.gain = np.clip(self.gain * factor, self.config.min_gain, 1.0)
        self._last_direction = step
        return self.gain * step

    # --- checkpointing ----------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return asdict(ACILState(
            theta=self.theta.tolist(), w=self.w.tolist(), phase=self.phase,
            critic_iteration=self.critic_iteration, batch=_encode_rows(self._rows),
            cycle=_encode_rows(self._cycle), steps=self.steps,
            actor_updates=self.actor_updates, critic_resets=self.critic_resets,
            last_td_scale=self.last_td_scale, gain=self.gain.tolist(),
            last_direction=self._last_direction.tolist(),
        ))

    def load_state_dict(self, state: dict[str, Any]) -> None:
        restored = ACILState(**state)
        theta = np.asarray(restored.theta, dtype=float)
        w = np.asarray(restored.w, dtype=float)
        if theta.shape != self.theta.shape or w.shape != self.w.shape:
            raise ValueError(
                f"checkpoint is for {theta.size} controllers / {w.size} features, "
                f"this learner has {self.theta.size} / {self.w.size}"
            )
        self.theta, self.w = theta, w
        self._probs = softmax(theta)
        self.phase, self.critic_iteration = restored.phase, restored.critic_iteration
        self._rows = _decode_rows(restored.batch)
        self._cycle = _decode_rows(restored.cycle)
        self.steps, self.actor_updates = restored.steps, restored.actor_updates
        self.critic_resets, self.last_td_scale = restored.critic_resets, restored.last_td_scale
        self.gain = np.asarray(restored.gain, dtype=float) if restored.gain else np.ones(self.num_controllers)
        self._last_direction = (
            np.asarray(restored.last_direction, dtype=float)
            if restored.last_direction else np.zeros(self.num_controllers)
        )


def _encode_rows(rows: list[tuple]) -> list[list[Any]]:
    return [
        [list(map(float, s)), int(m), float(r), list(map(float, s2)),
         None if p is None else list(map(float, p)), bool(d)]
        for s, m, r, s2, p, d in rows
    ]


def _decode_rows(rows: list[list[Any]]) -> list[tuple]:
    return [
        (np.asarray(s, dtype=float), int(m), float(r), np.asarray(s2, dtype=float),
         None if p is None else np.asarray(p, dtype=float), bool(d))
        for s, m, r, s2, p, d in rows
    ]
