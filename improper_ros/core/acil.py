"""ACIL: Actor-Critic based Improper Learning, Algorithms 2 (actor) and 3 (Critic-TD) of the paper.

Symbols (named once): theta mixture weights, pi_theta = softmax(theta), psi(m) = e_m - pi the
score, phi(s) critic features, w critic weights, V_w(s) = phi(s)^T w, the TD error
E_w(s, m, s') = r + gamma phi(s')^T w - phi(s)^T w, alpha actor step size, beta critic step size,
lambda Fisher regularisation, gamma discount, B actor batch, H critic batch, T_c critic
iterations, F = (1/B) sum psi psi^T the empirical Fisher, rho the restart distribution,
P_bar = gamma P + (1 - gamma) rho the actor's kernel, T_hat the output iterate.

The paper's loop, written as an online state machine fed one transition of one trajectory per
observe() call. Cycle t (one outer iteration of Alg. 2):

  critic (Alg. 3)  w_0; then T_c times: H transitions s' ~ P under pi_theta_t,
                   w_{k+1} = w_k + beta/H sum E_{w_k}(s, m, s') phi(s)
  actor (Alg. 2)   B transitions s' ~ P_bar under pi_theta_t, w_t = w_{T_c} frozen;
                   AC:  theta_{t+1} = theta_t + alpha/B sum E_{w_t} psi(m)
                   NAC: theta_{t+1} = theta_t + (F + lambda I)^-1 alpha/B sum E_{w_t} psi(m)
  output           theta_T_hat, T_hat uniform on {1, ..., T}

Where the paper is silent, ACILConfig names the choice; each default is the paper's reading:

- critic_init, w_0 of every cycle: "zero" (Alg. 3 initialises w_0 at every call, to a value the
  paper does not give; zero is the only value it could mean) or "warm" (w_0 = the previous
  cycle's w_T_c).
- restart, where s' ~ P_bar's restarts come from: "rho" (the actor's next state is drawn from
  rho with probability 1 - gamma, as Alg. 2 writes; rho is the environment's initial-state
  distribution, e.g. empty queues) or "none" (one trajectory: Sec. 4 says ACIL "does not require
  a forced reset along the run"). The learner only says when (restart_probability()); the
  driver that owns the environment draws and resets.
- output_iterate: "uniform" (theta_T_hat, a uniformly drawn iterate, by reservoir sampling with
  the learner's own seeded generator) or "last" (theta_T).

Episodes: a transition that terminated (done and not truncated) bootstraps nothing (1 - terminated
multiplies gamma); a truncated one (a time limit's cut) keeps gamma V_w(s'). The paper's queue
tasks are continuing (done is never set), so this changes nothing there.
Divergence guards: a critic step that leaves the floats resets w to zero (counted in stats), an
actor step that would make theta non-finite is skipped; in the finite regime neither acts.

Contextual mixtures (policy_features, core.contextual_policy): pi_Theta(m | s) = softmax(Theta f(s)),
Theta of shape M x d kept flat in theta; the actor's score becomes psi(s, m) = (e_m - pi(. | s)) (x) f(s)
and the NAC Fisher is over its M * d coordinates with the same lambda; the critic is unchanged.
policy_features = none is f = [1]: the stationary mixture, computed by the paper's code path itself.

Add-ons (core.acil_addons) plug into five named points of the two steps; with none, this is
exactly Alg. 2-3 (test/test_acil_is_the_papers_algorithm.py checks it against a literal
transcription). Live changes of the configuration (update_config) wait for the next cycle
boundary, so a batch is never judged by two batch sizes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from improper_ros.core.acil_addons import Addon
from improper_ros.core.checkpoint_schema import check_acil_state
from improper_ros.core.contextual_policy import ContextualPolicy
from improper_ros.core.features import FEATURE_KINDS, FeatureMap, feature_dim, make_features
from improper_ros.core.mixture import softmax
from improper_ros.core.policy_features import STATIONARY, check_policy_features
from improper_ros.core.rows import decode_rows, encode_rows

ALGORITHMS = ("nac", "ac")
CRITIC_INITS = ("zero", "warm")
RESTARTS = ("rho", "none")
OUTPUT_ITERATES = ("uniform", "last")
# fields whose change alters the critic's shape or meaning: fixed for a learner's life
SHAPE_FIELDS = ("features", "feature_scale", "policy_features", "policy_feature_scale")


@dataclass
class ACILConfig:
    """Alg. 2-3's inputs; the defaults are the paper's (appendix, "Choice of hyperparameters")."""

    algorithm: str = "nac"  # 'AC' or 'NAC'
    actor_step_size: float = 1e-4  # alpha
    critic_step_size: float = 1e-3  # beta
    fisher_regularization: float = 0.1  # lambda
    discount: float = 0.9  # gamma
    actor_batch: int = 50  # B
    critic_batch: int = 30  # H
    critic_iterations: int = 20  # T_c
    features: str = "buffer_scaled"  # phi
    # the queue buffer, which "is used to normalize ||phi(s)||"; or one scale per state dimension
    feature_scale: float | list[float] = 1000.0
    theta_init: list[float] | None = None  # None: theta_0 = (1, ..., 1)
    policy_features: str = STATIONARY  # f(s) of pi_Theta(m | s) = softmax(Theta f(s)); none: f = [1]
    policy_feature_scale: float = 1.0  # states are divided by this before f
    critic_init: str = "zero"
    restart: str = "rho"
    output_iterate: str = "uniform"
    seed: int = 0  # of the output iterate's draw

    def __post_init__(self) -> None:
        if np.ndim(self.feature_scale):  # one scale per state dimension: a plain list, compared and saved as such
            self.feature_scale = [float(v) for v in np.ravel(self.feature_scale)]

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        choices = {"algorithm": ALGORITHMS, "features": FEATURE_KINDS, "critic_init": CRITIC_INITS,
                   "restart": RESTARTS, "output_iterate": OUTPUT_ITERATES}
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {', '.join(allowed)}, got {getattr(self, name)!r}")
        check_policy_features(self.policy_features)
        for name in ("actor_step_size", "critic_step_size", "fisher_regularization", "feature_scale",
                     "policy_feature_scale"):
            value = np.asarray(getattr(self, name), dtype=float)
            if not (value.size and np.all(np.isfinite(value)) and np.all(value > 0)):
                raise ValueError(f"{name} must be a positive finite number, got {getattr(self, name)!r}")
        if not 0.0 <= self.discount < 1.0:
            raise ValueError(f"discount must be in [0, 1), got {self.discount!r}")
        for name in ("actor_batch", "critic_batch", "critic_iterations"):
            value = getattr(self, name)
            whole = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
            if not (whole and float(value).is_integer() and value >= 1):  # 2.5 would cut batches silently
                raise ValueError(f"{name} must be a whole number at least 1, got {value!r}")


@dataclass
class ACILState:
    """Everything a restart must restore (checkpointed as asdict)."""

    theta: list[float]
    w: list[float]
    phase: str = "critic"  # of the cycle in progress: "critic" or "actor"
    critic_iteration: int = 0  # k of Alg. 3
    rows: list[list[Any]] = field(default_factory=list)  # the batch in progress: s, m, r, s', p, terminated
    steps: int = 0
    actor_updates: int = 0  # t of Alg. 2
    critic_resets: int = 0
    last_td_scale: float = 0.0
    output_theta: list[float] = field(default_factory=list)
    output_rng: dict[str, Any] = field(default_factory=dict)
    addons: dict[str, Any] = field(default_factory=dict)
    fingerprint: dict[str, Any] = field(default_factory=dict)


class ACIL:
    """Online ACIL over num_controllers controllers (implements core.learner.Learner)."""

    def __init__(self, config: ACILConfig, num_controllers: int, state_dim: int,
                 addons: Sequence[Addon] = (), phi: FeatureMap | None = None) -> None:
        """phi: the critic's features, a map from a batch of states (rows) to their features (rows),
        in place of config.features."""
        config.validate()
        self.config = config
        self._pending: ACILConfig | None = None
        self.addons = list(addons)
        self.state_dim = state_dim
        self._custom_phi = phi is not None
        self._phi = phi if phi is not None else make_features(config.features, state_dim, config.feature_scale)
        self._policy: ContextualPolicy | None = None  # None: the stationary mixture
        if config.policy_features != STATIONARY:
            self._policy = ContextualPolicy(config.policy_features, config.policy_feature_scale, num_controllers,
                                            state_dim)
            theta = self._policy.initial_theta(config.theta_init)
        else:
            theta = np.ones(num_controllers) if config.theta_init is None else np.asarray(config.theta_init, float)
        if theta.shape != (num_controllers * self.policy_dim,) or not np.all(np.isfinite(theta)):
            raise ValueError(f"theta_init must be {num_controllers} finite numbers, got {config.theta_init!r}")
        self._theta = theta.copy()
        self._state = np.zeros(state_dim)  # the latest s' observed: where probabilities() looks by default
        self._probs = softmax(self._theta)
        self.w = np.zeros(feature_dim(config.features, state_dim) if phi is None else _phi_dim(phi, state_dim))
        self.phase = "critic"
        self.critic_iteration = 0
        self._rows: list[tuple] = []
        self.steps = 0
        self.actor_updates = 0
        self.critic_resets = 0
        self.last_td_scale = 0.0
        self._output_rng = np.random.default_rng(config.seed)
        self._output_theta = self._theta.copy()
        for addon in self.addons:
            addon.resize(self._theta.size)

    # --- the learner protocol -----------------------------------------------
    @property
    def theta(self) -> np.ndarray:
        return self._theta.copy()

    @property
    def num_controllers(self) -> int:
        return self._theta.size // self.policy_dim

    @property
    def policy_dim(self) -> int:
        """d, the length of f(s) (1: stationary)."""
        return 1 if self._policy is None else self._policy.dim

    def probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        if self._policy is None:
            return self._probs
        return self._policy.probabilities(self._theta, self._state if state is None else state)

    def output_probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        theta = self._output_theta if self.config.output_iterate == "uniform" else self._theta
        if self._policy is None:
            return softmax(theta)
        return self._policy.probabilities(theta, self._state if state is None else state)

    def critic_weights(self) -> np.ndarray:
        return self.w.copy()

    def set_critic_weights(self, weights: np.ndarray) -> None:
        weights = np.asarray(weights, dtype=float)
        if weights.shape != self.w.shape:
            raise ValueError(f"critic has {self.w.size} weights, got {weights.size}")
        self.w = weights.copy()

    def restart_probability(self) -> float:
        # P_bar restarts the actor's samples only; Alg. 3's critic samples follow P
        return 1.0 - self.config.discount if self.config.restart == "rho" and self.phase == "actor" else 0.0

    def observe(self, state: np.ndarray, controller: int, reward: float, next_state: np.ndarray,
                probs_used: np.ndarray | None = None, done: bool = False, truncated: bool = False) -> None:
        # a row's last field is "terminated": only a terminal s' has no value to bootstrap from
        self._rows.append((state, controller, reward, next_state, probs_used, done and not truncated))
        self._state = next_state
        self.steps += 1
        critic = self.phase == "critic"
        if len(self._rows) < (self.config.critic_batch if critic else self.config.actor_batch):
            return
        # Extreme inputs may overflow inside a batch step; the steps' own guards (critic reset,
        # actor step skipped) decide what to do with a non-finite result, so numpy need not warn.
        with np.errstate(over="ignore", invalid="ignore"):
            if critic:
                self._critic_step()
            else:
                self._actor_step()

    def resize(self, theta: Sequence[float]) -> None:
        theta = np.asarray(theta, dtype=float).ravel()
        if theta.size < 1 or theta.size % self.policy_dim or not np.all(np.isfinite(theta)):
            raise ValueError(f"theta must be finite weights, {self.policy_dim} per controller, got {theta!r}")
        if self._policy is not None:
            self._policy.num_controllers = theta.size // self.policy_dim
        self._theta = theta.copy()
        self._probs = softmax(self._theta)
        self._output_theta = self._theta.copy()
        self._rows.clear()  # they hold the old controllers' indices and probabilities
        for addon in self.addons:
            addon.resize(theta.size)

    def stats(self) -> dict[str, float]:
        return {"td_error_scale": self.last_td_scale, "critic_norm": float(np.linalg.norm(self.w)),
                "steps": float(self.steps), "actor_updates": float(self.actor_updates),
                "critic_resets": float(self.critic_resets), "pending": float(self.pending_transitions())}

    def pending_transitions(self) -> int:
        """Transitions held for a step not yet taken (bounded by one cycle)."""
        return len(self._rows) + sum(addon.pending() for addon in self.addons)

    def update_config(self, config: ACILConfig) -> None:
        """Take a new configuration at the next cycle boundary (at once if the learner is at one)."""
        config.validate()
        changed = [name for name in SHAPE_FIELDS if getattr(config, name) != getattr(self.config, name)]
        if changed:
            raise ValueError(f"{', '.join(changed)} cannot change while learning (it changes the critic)")
        self._pending = replace(config)
        if self.phase == "critic" and self.critic_iteration == 0 and not self._rows:
            self._begin_cycle()

    # --- Alg. 3: one critic batch -------------------------------------------
    def _critic_step(self) -> None:
        td, phi = self._td_errors(self._rows)
        direction = td @ phi / len(td)  # (1/H) sum E_w phi(s)
        for addon in self.addons:
            direction = addon.critic_direction(direction, phi)
        w = self.w + self.config.critic_step_size * direction
        if not np.all(np.isfinite(w)):
            # divergence guard: a critic that left the floats is worth nothing
            w = np.zeros_like(self.w)
            self.critic_resets += 1
        self.w = w
        for addon in self.addons:
            addon.critic_rows_done(self._rows)
        self._rows = []
        self.critic_iteration += 1
        if self.critic_iteration >= self.config.critic_iterations:
            self.phase, self.critic_iteration = "actor", 0

    # --- Alg. 2: one actor step ---------------------------------------------
    def _actor_step(self) -> None:
        rows = self._rows
        for addon in self.addons:
            rows = addon.actor_rows(rows)
        td, _ = self._td_errors(rows)
        probs = np.array([self.probabilities(s) if p is None else p for s, _, _, _, p, _ in rows], dtype=float)
        psi = -probs
        psi[np.arange(len(rows)), [row[1] for row in rows]] += 1.0  # psi(m) = e_m - pi
        if self._policy is not None:
            psi = self._policy.score(psi, [row[0] for row in rows])  # psi(s, m) = (e_m - pi(. | s)) (x) f(s)
        self.last_td_scale = float(np.std(td))
        for addon in self.addons:
            td = addon.actor_td(td)
        step = self.config.actor_step_size * (td @ psi) / len(td)  # alpha/B sum E_w psi(m)
        if self.config.algorithm == "nac":
            fisher = psi.T @ psi / len(td)  # F_t
            step = np.linalg.solve(fisher + self.config.fisher_regularization * np.eye(psi.shape[1]), step)
        for addon in self.addons:
            step = addon.actor_step(step)
        theta = self._theta + step
        if np.all(np.isfinite(theta)):
            self._theta = theta
            self._probs = softmax(theta)
            self.actor_updates += 1
            # reservoir sampling: after t updates each of theta_1..theta_t is the output w.p. 1/t
            if self._output_rng.random() * self.actor_updates < 1.0:
                self._output_theta = theta.copy()
        self._rows = []
        self.phase = "critic"
        self._begin_cycle()

    def _begin_cycle(self) -> None:
        if self._pending is not None:
            self.config, self._pending = self._pending, None
        if self.config.critic_init == "zero":
            self.w = np.zeros_like(self.w)  # Alg. 3's "Initialize: w_0" at every call

    def _td_errors(self, rows: list[tuple]) -> tuple[np.ndarray, np.ndarray]:
        """E_w(s, m, s') of every row with the current w, and phi(s)."""
        states, _, rewards, next_states, _, dones = zip(*rows, strict=True)
        both = self._phi(np.asarray(states + next_states, dtype=float))  # one feature call for s and s'
        phi, phi_next = both[: len(states)], both[len(states):]
        bootstrap = self.config.discount * (1.0 - np.asarray(dones, dtype=float))
        td = np.asarray(rewards, dtype=float) + bootstrap * (phi_next @ self.w) - phi @ self.w
        return td, phi

    # --- checkpointing ------------------------------------------------------
    def fingerprint(self) -> dict[str, Any]:
        """What a checkpoint must match to be this learner's: the algorithm's kind and the critic's shape."""
        return {"learner": "acil", "addons": [addon.name for addon in self.addons],
                "features": "callable" if self._custom_phi else self.config.features,
                "feature_scale": self.config.feature_scale,
                "controllers": self.num_controllers, "critic": int(self.w.size),
                "policy_features": self.config.policy_features,
                "policy_feature_scale": self.config.policy_feature_scale}

    def state_dict(self) -> dict[str, Any]:
        return asdict(ACILState(
            theta=self._theta.tolist(), w=self.w.tolist(), phase=self.phase,
            critic_iteration=self.critic_iteration, rows=encode_rows(self._rows), steps=self.steps,
            actor_updates=self.actor_updates, critic_resets=self.critic_resets,
            last_td_scale=self.last_td_scale, output_theta=self._output_theta.tolist(),
            output_rng=self._output_rng.bit_generator.state,
            addons={addon.name: addon.state_dict() for addon in self.addons},
            fingerprint=self.fingerprint(),
        ))

    def load_state_dict(self, state: dict[str, Any]) -> None:
        check_acil_state(state, None)  # every field, before anything changes; the sizes below
        try:
            restored = ACILState(**state)
        except TypeError as error:
            raise ValueError(f"not an ACIL checkpoint: {error}") from None
        mine = self.fingerprint()
        # checkpoints written before contextual policies existed hold a stationary mixture
        theirs = {"policy_features": STATIONARY, "policy_feature_scale": 1.0, **(restored.fingerprint or {})}
        differs = [f"{key} {theirs.get(key)!r} (this learner: {value!r})" for key, value in mine.items()
                   if theirs.get(key) != value]
        if differs:
            raise ValueError("checkpoint is for another learner: " + "; ".join(differs))
        if len(restored.theta) != self._theta.size:
            raise ValueError(f"checkpoint's theta has {len(restored.theta)} weights, this learner's Theta "
                             f"{self.num_controllers} x {self.policy_dim}")
        check_acil_state(state, self.num_controllers, self.state_dim, self.w.size)
        self._theta = np.asarray(restored.theta, dtype=float)
        self._probs = softmax(self._theta)
        self.w = np.asarray(restored.w, dtype=float)
        self.phase, self.critic_iteration = restored.phase, restored.critic_iteration
        self._rows = decode_rows(restored.rows)
        self.steps, self.actor_updates = restored.steps, restored.actor_updates
        self.critic_resets, self.last_td_scale = restored.critic_resets, restored.last_td_scale
        self._output_theta = np.asarray(restored.output_theta or restored.theta, dtype=float)
        if restored.output_rng:
            self._output_rng.bit_generator.state = restored.output_rng
        for addon in self.addons:
            addon.load_state_dict(restored.addons.get(addon.name, {}))


def _phi_dim(phi: FeatureMap, state_dim: int) -> int:
    """The length of phi(s), from one call on a zero state; ValueError unless it is rows of finite numbers."""
    features = np.asarray(phi(np.zeros((1, state_dim))), dtype=float)
    if features.ndim != 2 or features.shape[0] != 1 or features.shape[1] < 1 or not np.all(np.isfinite(features)):
        raise ValueError(f"features must map a (1, {state_dim}) batch of states to one row of finite numbers, "
                         f"got shape {features.shape}")
    return features.shape[1]
