"""Blocks: a zeroth-order mixture learner on one run, for tasks whose effects play out slowly.

Symbols (named once): theta mixture weights, pi_theta = softmax(theta), J(theta) the mixture's
value (the mean reward per step of the mixture held in steady state, or by episodes its mean
episode return), u a random unit direction orthogonal to (1, ..., 1) (the only directions that
change pi), alpha the perturbation radius, eta the step size, k0 its decay's scale, S the length of
a turn (ticks, or episodes), W the ticks at a turn's start that are not scored, K the turns of one
estimate, rho the weight of the newest estimate in the running mean square, beta the answer's
averaging weight.

One gradient estimate (a "pair") plays pi_+ = softmax(theta + alpha u) and pi_- = softmax(theta -
alpha u) in K turns of S, alternating, starting with a random sign. The first W ticks of a turn carry
the previous turn's state and are left out (a robot's error takes seconds to settle after its mix
changes; a turn must be long against that, or the difference measures the last turn). With J_+ and
J_- the mean rewards (returns) scored under each sign, k the estimates so far,

    d = (J_+ - J_-) / (2 alpha)                        (an estimate of dJ/dtheta along u)
    s = (1 - rho) s + rho d^2                          (its running mean square; s = d^2 at the first)
    theta = theta + eta_k (d / sqrt(s)) u,  eta_k = eta / sqrt(1 + k / k0)

The normalised step makes eta a step in theta-space whatever the reward's scale (as td_standardise
does for ACIL) and bounds it by eta / sqrt(rho); k0 = 0 keeps eta fixed. E[d u] is the gradient of
J smoothed over the alpha-ball, over M - 1: the update points uphill on average (the gradient check
of evaluate/gradient_check.py measures it). The answer, output_probabilities(), is softmax of an
exponential average of theta, weight beta per estimate: the last iterates wander by about eta_k
around the optimum, their mean less.

Units. "ticks" (continuing tasks, a robot): the mean reward per tick; an episode end changes
nothing, its reward (a penalty) is scored like any other. "episodes" (episodic tasks, gymnasium):
S counts whole episodes, nothing is left out, J is a sign's mean episode return, discounted by
`discount` when the task's value is (the chain's V(s_1)); a termination or a cut ends an episode
alike: the return is the episode's as it was run. "auto" (the default):
ticks until the first episode end arrives, then episodes for good (the estimate in progress is
dropped): an environment that ends episodes is episodic, and one that never does (a continuing
run: run_rollout and the mixer without done_topic never say done) is learned over ticks.

Context (ticks only, optional): with `context` naming state fields the controllers do not move (the
robot's curvature ahead), every tick's reward is also fitted on those fields' recent history
(core.context_baseline), and a sign's J is its mean reward less its mean baseline, the same fitted
weights for both signs: a control variate that takes out what the place on the course adds.

restart_probability() is 0: the learner never asks a driver to reset; it learns from the one
trajectory it is fed (in process or through ROS alike).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from improper_ros.core.checkpoint_schema import check_blocks_state
from improper_ros.core.context_baseline import ContextBaseline
from improper_ros.core.learner import WithoutCritic, check_fingerprint, check_theta_init, whole_number
from improper_ros.core.mixture import softmax

UNITS = ("auto", "ticks", "episodes")


@dataclass
class BlocksConfig:
    """The learner's settings; the ticks defaults are the robot's (20 Hz ticks: 15 s turns, 3 s settling)."""

    turn: int = 300  # S in ticks
    settle: int = 60  # W
    turn_episodes: int = 1  # S in episodes
    turns: int = 2  # K, even: as many turns of each sign
    perturbation: float = 0.5  # alpha
    step_size: float = 0.3  # eta
    step_decay: float = 0.0  # k0; 0: eta fixed
    discount: float = 1.0  # episodes: J is the mean of sum gamma^t r_t (1: the return)
    square_weight: float = 0.1  # rho
    average_weight: float = 0.1  # beta
    unit: str = "auto"
    context: list[int] = field(default_factory=list)  # state fields of the baseline; [] = none
    theta_init: list[float] | None = None  # None: uniform

    def validate(self, num_controllers: int) -> None:
        """ValueError naming the first bad field."""
        if self.unit not in UNITS:
            raise ValueError(f"unit must be one of {', '.join(UNITS)}, got {self.unit!r}")
        for name in ("turn", "turn_episodes"):
            if not whole_number(getattr(self, name), 1):
                raise ValueError(f"{name} must be a whole number at least 1, got {getattr(self, name)!r}")
        if not whole_number(self.turns, 2) or self.turns % 2:
            raise ValueError(f"turns must be an even whole number at least 2 (as many of each sign), "
                             f"got {self.turns!r}")
        if not whole_number(self.settle, 0) or self.settle >= self.turn:
            raise ValueError(f"settle must be a whole number in [0, turn), got {self.settle!r}")
        for name in ("perturbation", "step_size"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        if not 0.0 < self.discount <= 1.0:
            raise ValueError(f"discount must be in (0, 1], got {self.discount!r}")
        if not (np.isfinite(self.step_decay) and self.step_decay >= 0):
            raise ValueError(f"step_decay must be a number >= 0 (0: no decay), got {self.step_decay!r}")
        for name in ("square_weight", "average_weight"):
            value = getattr(self, name)
            if not (np.isfinite(value) and 0 < value <= 1):
                raise ValueError(f"{name} must be in (0, 1], got {value!r}")
        if num_controllers < 2:
            raise ValueError("blocks needs at least two controllers: with one there is no direction to learn")
        if self.context:
            ContextBaseline(self.context)  # ValueError naming the fields
        check_theta_init(self.theta_init, num_controllers)


@dataclass
class BlocksState:
    """Everything a restart must restore (checkpointed as asdict)."""

    theta: list[float]
    average: list[float]  # the exponential average of theta: the answer
    direction: list[float]  # u of the pair in progress
    mode: str = "ticks"  # the unit in use: ticks or episodes (auto starts with ticks)
    sign: int = 1  # of the turn in progress
    turn: int = 0  # turns of the pair done
    turn_length: int = 0  # ticks (or episodes) into the turn in progress
    sums: list[float] = field(default_factory=lambda: [0.0, 0.0])  # scored reward (or return), + and -
    counts: list[int] = field(default_factory=lambda: [0, 0])  # scored ticks (or episodes), + and -
    episode_return: float = 0.0  # episodes: the (discounted) return of the episode in progress
    episode_steps: int = 0  # episodes: its steps so far (t of gamma^t)
    feature_sums: list[list[float]] = field(default_factory=list)  # context: scored f(s), + and -
    baseline: dict[str, Any] = field(default_factory=dict)  # context: the fit (ContextBaseline.state_dict)
    mean_square: float = 0.0  # s; 0 before the first estimate
    updates: int = 0
    steps: int = 0
    rng: dict[str, Any] = field(default_factory=dict)
    fingerprint: dict[str, Any] = field(default_factory=dict)  # what a checkpoint must match (Blocks.fingerprint)


class Blocks(WithoutCritic):
    """The learner above (implements core.learner.Learner)."""

    def __init__(self, config: BlocksConfig, num_controllers: int, seed: int = 0) -> None:
        config.validate(num_controllers)
        self.config = config
        self._pending: BlocksConfig | None = None
        self.num_controllers = num_controllers
        self.rng = np.random.default_rng(seed)
        self.baseline = ContextBaseline(config.context) if config.context else None
        theta = np.zeros(num_controllers) if config.theta_init is None else np.asarray(config.theta_init, float)
        self.state = BlocksState(theta=theta.tolist(), average=theta.tolist(), direction=[0.0] * num_controllers,
                                 mode="episodes" if config.unit == "episodes" else "ticks")
        self._start_pair()

    # --- the learner protocol -------------------------------------------------
    @property
    def theta(self) -> np.ndarray:
        return np.array(self.state.theta)

    def probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        """The mixture of the turn in progress: softmax(theta +- alpha u)."""
        return self._probs

    def output_probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        """softmax of the averaged theta: the answer so far."""
        return softmax(np.asarray(self.state.average))

    def observe(self, state: np.ndarray, controller: int, reward: float, next_state: np.ndarray,
                probs_used: np.ndarray | None = None, done: bool = False, truncated: bool = False) -> None:
        s, c = self.state, self.config
        s.steps += 1
        if s.mode == "ticks" and done and c.unit == "auto":
            s.mode = "episodes"  # the environment ends episodes: J is an episode's return from now on
            self._start_pair()
            return
        side = 0 if s.sign > 0 else 1
        if s.mode == "episodes":
            s.episode_return += c.discount ** s.episode_steps * float(reward)
            s.episode_steps += 1
            if not done:
                return
            s.sums[side] += s.episode_return
            s.counts[side] += 1
            s.episode_return, s.episode_steps = 0.0, 0
            length = c.turn_episodes
        else:
            features = None
            if self.baseline is not None:
                features = self.baseline.features(state)  # the place of the tick the reward is for
                self.baseline.fit(features, reward)
            if s.turn_length >= c.settle:
                s.sums[side] += float(reward)
                s.counts[side] += 1
                if features is not None:
                    self._feature_sums[side] += features
            length = c.turn
        s.turn_length += 1
        if s.turn_length < length:
            return
        s.turn += 1
        if s.turn < c.turns:
            s.sign, s.turn_length = -s.sign, 0
            self._probs = self._turn_probabilities()
        else:
            self._update()

    def resize(self, theta: Sequence[float]) -> None:
        """Continue over len(theta) controllers from theta: the estimate in progress is dropped, the average
        restarts at theta (it averaged another set), the mean square is kept (it is the reward's scale)."""
        theta = np.asarray(theta, dtype=float).ravel()
        if theta.size < 2 or not np.all(np.isfinite(theta)):
            raise ValueError(f"theta must be at least two finite weights, got {theta!r}")
        self.num_controllers = theta.size
        s = self.state
        s.theta, s.average, s.direction = theta.tolist(), theta.tolist(), [0.0] * theta.size
        self._start_pair()

    def stats(self) -> dict[str, float]:
        return {"updates": float(self.state.updates), "steps": float(self.state.steps),
                "turn": float(self.state.turn), "mean_square": float(self.state.mean_square),
                "episodes_unit": float(self.state.mode == "episodes")}

    def update_config(self, config: BlocksConfig) -> None:
        """Take a new configuration at the next pair boundary (at once if the learner is at one)."""
        config.validate(self.num_controllers)
        if config.unit != self.config.unit:
            raise ValueError("unit cannot change while learning (it changes what a pair counts)")
        self._pending = replace(config)
        s = self.state
        if s.turn == 0 and s.turn_length == 0 and s.episode_steps == 0:
            self.config, self._pending = self._pending, None

    def fingerprint(self) -> dict[str, Any]:
        """What a checkpoint must match to be this learner's: its kind, controllers and context fields."""
        return {"learner": "blocks", "controllers": self.num_controllers, "context": list(self.config.context)}

    def state_dict(self) -> dict[str, Any]:
        self.state.rng = self.rng.bit_generator.state
        self.state.fingerprint = self.fingerprint()
        if self.baseline is not None:
            self.state.baseline = self.baseline.state_dict()
            self.state.feature_sums = self._feature_sums.tolist()
        return asdict(self.state)

    def load_state_dict(self, state: dict[str, Any]) -> None:
        check_blocks_state(state, self.num_controllers)  # every field, before anything changes
        restored = BlocksState(**state)
        check_fingerprint(self.fingerprint(), restored.fingerprint)
        c = self.config
        fits = restored.turn < c.turns and restored.turn_length < (c.turn_episodes if restored.mode == "episodes"
                                                                   else c.turn)
        if not fits:
            raise ValueError(f"checkpoint's pair (turn {restored.turn}, {restored.turn_length} into it) does not fit "
                             f"this learner's {c.turns} turns of {c.turn} ticks or {c.turn_episodes} episodes")
        if c.unit != "auto" and restored.mode != c.unit:
            raise ValueError(f"checkpoint learned over {restored.mode}, this learner's unit is {c.unit}")
        if (self.baseline is not None) != bool(restored.baseline):
            raise ValueError("checkpoint's context baseline does not match this learner's context setting")
        if self.baseline is not None:
            sums = np.asarray(restored.feature_sums, dtype=float)
            if sums.shape != (2, self.baseline.dim):
                raise ValueError(f"checkpoint's feature sums are {sums.shape}, this learner's (2, {self.baseline.dim})")
            self.baseline.load_state_dict(restored.baseline)  # ValueError before anything changes
            self._feature_sums = sums
        self.state = restored
        if restored.rng:
            self.rng.bit_generator.state = restored.rng
        self._probs = self._turn_probabilities()

    # --- one pair -------------------------------------------------------------
    def _start_pair(self) -> None:
        s = self.state
        if self._pending is not None:
            self.config, self._pending = self._pending, None
        u = self.rng.standard_normal(self.num_controllers)
        u -= u.mean()  # the (1, ..., 1) part changes no mixture
        s.direction = (u / np.linalg.norm(u)).tolist()
        s.sign = 1 if self.rng.random() < 0.5 else -1
        s.turn, s.turn_length, s.sums, s.counts = 0, 0, [0.0, 0.0], [0, 0]
        s.episode_return, s.episode_steps = 0.0, 0
        self._feature_sums = np.zeros((2, self.baseline.dim if self.baseline is not None else 0))
        self._probs = self._turn_probabilities()

    def _turn_probabilities(self) -> np.ndarray:
        s = self.state
        return softmax(np.asarray(s.theta) + s.sign * self.config.perturbation * np.asarray(s.direction))

    def _update(self) -> None:
        s, c = self.state, self.config
        means = np.array(s.sums) / np.array(s.counts)
        if self.baseline is not None and s.mode == "ticks":
            means = means - (self._feature_sums / np.array(s.counts)[:, None]) @ self.baseline.weights()
        d = (means[0] - means[1]) / (2.0 * c.perturbation)
        if np.isfinite(d):  # a reward the caller let through as inf would otherwise poison s for good
            weight = 1.0 if s.updates == 0 else c.square_weight
            s.mean_square = float((1.0 - weight) * s.mean_square + weight * d * d)
            if s.mean_square > 0.0:
                eta = c.step_size / np.sqrt(1.0 + s.updates / c.step_decay) if c.step_decay > 0 else c.step_size
                theta = np.asarray(s.theta) + eta * d / np.sqrt(s.mean_square) * np.asarray(s.direction)
                s.theta = theta.tolist()
                s.average = ((1.0 - c.average_weight) * np.asarray(s.average) + c.average_weight * theta).tolist()
            s.updates += 1
        self._start_pair()
