"""Halving: successive halving over a grid of fixed mixtures, on one continuing run.

Symbols (named once): A_r the mixtures still in the race in round r, B the ticks of one block, W
the ticks at a block's start that are not scored, n_r the blocks each mixture of A_r plays in round
r, kappa the fraction of A_r kept for round r + 1 (at least one), J_hat(pi) the mean reward per
scored tick of mixture pi over every block it played so far.

A robot's mixture shows its worth only over seconds: a tick's reward says little about the tick's
controller, and what a mixture does to the tracking error plays out long after it was chosen
(the issue's gradient checks: ACIL's short-horizon advantages point the wrong way). So this learner
never credits a tick: it holds a fixed mixture for a whole block, scores the block's last B - W
ticks (the first W carry the previous block's state), and compares mixtures by J_hat.

    A_0 = the simplex grid with step `grid_step` (every mixture a multiple of it)
    round r: every pi in A_r plays n_r blocks, in an order drawn afresh (interleaved: pi_1 .. pi_k,
             then again), so that no mixture always meets the same part of the course
    A_{r+1} = the ceil(kappa |A_r|) mixtures of A_r with the best J_hat
    until one is left: the answer; it is then held (probabilities() is the answer) for good.

n_r = blocks * 2^r: the fewer mixtures are left, the more each plays, so the last comparisons,
between close mixtures, are the longest. The answer so far (output_probabilities) is the start
(softmax(theta_init), uniform by default) until every mixture of A_0 has played a block, then the
mixture with the best J_hat among A_r.

With `context` naming state fields the controllers do not move (the robot's curvature ahead), each
tick's reward is also fitted on those fields (core.context_baseline), and J_hat uses the reward less
its baseline: a control variate that takes out what the place on the course adds, as in core.blocks.

It scores rewards per tick, as a continuing run earns them; an episode's end changes nothing (a
departure's penalty is scored like any other reward). For an episodic task, whose value is an
episode's return, blocks over episodes (core.blocks, unit episodes) is the block learner to use.

restart_probability() is 0: it learns from the one trajectory it is fed. theta (the protocol's
softmax weights, what mixer/learning publishes) is log of the answer so far, floored at LOG_FLOOR for
the grid's zeros; probabilities() is the mixture of the block in progress.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from improper_ros.core.checkpoint_schema import check_halving_state
from improper_ros.core.context_baseline import ContextBaseline
from improper_ros.core.learner import WithoutCritic, check_fingerprint, check_theta_init, whole_number
from improper_ros.core.mixture import softmax
from improper_ros.core.simplex_grid import simplex_grid

MAX_ARMS = 10_000  # mixtures in one race: each plays at least a block, so more is a mistake in the step
LOG_FLOOR = -30.0  # log of a grid zero: softmax of it is 1e-13 of the rest


@dataclass
class HalvingConfig:
    """The learner's settings; the defaults are the robot's (20 Hz ticks: 30 s blocks, 5 s settling)."""

    grid_step: float = 0.25  # the grid: 15 mixtures for 3 controllers
    block: int = 600  # B in ticks
    settle: int = 100  # W
    blocks: int = 1  # n_0; n_r = blocks * 2^r
    keep: float = 1.0 / 3.0  # kappa
    context: list[int] = field(default_factory=list)  # state fields of the baseline; [] = none
    theta_init: list[float] | None = None  # the start's mixture (the answer before any score); None: uniform

    def validate(self, num_controllers: int) -> None:
        """ValueError naming the first bad field."""
        if num_controllers < 2:
            raise ValueError("halving needs at least two controllers: with one there is nothing to choose")
        step = self.grid_step
        if not (isinstance(step, (int, float)) and 0.0 < step <= 1.0 and abs(1.0 / step - round(1.0 / step)) < 1e-9):
            raise ValueError(f"grid_step must be 1/n for a whole n >= 1 (0.5, 0.25, 0.2, 0.1, ...), got {step!r}")
        if math.comb(int(round(1.0 / step)) + num_controllers - 1, num_controllers - 1) > MAX_ARMS:
            raise ValueError(f"grid_step {step!r} makes more than {MAX_ARMS:,} mixtures of {num_controllers} "
                             "controllers")
        if not whole_number(self.block, 1):
            raise ValueError(f"block must be a whole number at least 1, got {self.block!r}")
        if not whole_number(self.settle, 0) or self.settle >= self.block:
            raise ValueError(f"settle must be a whole number in [0, block), got {self.settle!r}")
        if not whole_number(self.blocks, 1):
            raise ValueError(f"blocks must be a whole number at least 1, got {self.blocks!r}")
        if not (isinstance(self.keep, (int, float)) and 0.0 < self.keep < 1.0):
            raise ValueError(f"keep must be in (0, 1), got {self.keep!r}")
        if self.context:
            ContextBaseline(self.context)  # ValueError naming the fields
        check_theta_init(self.theta_init, num_controllers)


@dataclass
class HalvingState:
    """Everything a restart must restore (checkpointed as asdict)."""

    arms: list[list[float]]  # A_0, the grid
    active: list[int]  # A_r: indices into arms
    schedule: list[int]  # the arms still to play in this round, in order (the one playing first)
    round: int = 0
    block_length: int = 0  # ticks into the block in progress
    sums: list[float] = field(default_factory=list)  # per arm: scored reward less baseline
    counts: list[int] = field(default_factory=list)  # per arm: scored ticks
    feature_sums: list[list[float]] = field(default_factory=list)  # context: per arm, scored f(s)
    baseline: dict[str, Any] = field(default_factory=dict)  # context: the fit (ContextBaseline.state_dict)
    winner: int = -1  # the answer once one arm is left; -1 before
    steps: int = 0
    rng: dict[str, Any] = field(default_factory=dict)
    fingerprint: dict[str, Any] = field(default_factory=dict)


class Halving(WithoutCritic):
    """The learner above (implements core.learner.Learner)."""

    def __init__(self, config: HalvingConfig, num_controllers: int, seed: int = 0) -> None:
        config.validate(num_controllers)
        self.config = config
        self.num_controllers = num_controllers
        self.rng = np.random.default_rng(seed)
        self.baseline = ContextBaseline(config.context) if config.context else None
        self.start = (np.full(num_controllers, 1.0 / num_controllers) if config.theta_init is None
                      else softmax(np.asarray(config.theta_init, dtype=float)))
        arms = [list(p) for p in simplex_grid(num_controllers, config.grid_step)]
        dim = self.baseline.dim if self.baseline is not None else 0
        self.state = HalvingState(arms=arms, active=list(range(len(arms))), schedule=[],
                                  sums=[0.0] * len(arms), counts=[0] * len(arms),
                                  feature_sums=[[0.0] * dim for _ in arms])
        self._new_round()

    # --- the learner protocol -------------------------------------------------
    @property
    def theta(self) -> np.ndarray:
        return np.maximum(np.log(np.maximum(self.output_probabilities(), 1e-300)), LOG_FLOOR)

    def probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        """The mixture of the block in progress (the winner once the race is over)."""
        s = self.state
        return np.array(s.arms[s.winner if s.winner >= 0 else s.schedule[0]])

    def output_probabilities(self, state: np.ndarray | None = None) -> np.ndarray:
        """The winner; before it, the leader among A_r once every arm of A_0 has a score; else the start."""
        s = self.state
        if s.winner >= 0:
            return np.array(s.arms[s.winner])
        if min(s.counts) == 0:
            return self.start.copy()
        return np.array(s.arms[self._ranked(s.active)[0]])

    def observe(self, state: np.ndarray, controller: int, reward: float, next_state: np.ndarray,
                probs_used: np.ndarray | None = None, done: bool = False, truncated: bool = False) -> None:
        s, c = self.state, self.config
        s.steps += 1
        if s.winner >= 0 or not math.isfinite(float(reward)):
            return  # the race is over; a non-finite reward scores nothing
        features = None
        if self.baseline is not None:
            features = self.baseline.features(state)  # the place of the tick the reward is for
            self.baseline.fit(features, reward)
        if s.block_length >= c.settle:
            arm = s.schedule[0]
            s.sums[arm] += float(reward)
            s.counts[arm] += 1
            if features is not None:
                s.feature_sums[arm] = (np.asarray(s.feature_sums[arm]) + features).tolist()
        s.block_length += 1
        if s.block_length < c.block:
            return
        s.block_length = 0
        s.schedule.pop(0)
        if not s.schedule:
            self._end_round()

    def resize(self, theta: Sequence[float]) -> None:
        """Another set of controllers: the race starts again on their grid (scores of the old set mean nothing)."""
        theta = np.asarray(theta, dtype=float).ravel()
        if theta.size < 2 or not np.all(np.isfinite(theta)):
            raise ValueError(f"theta must be at least two finite weights, got {theta!r}")
        config = replace(self.config, theta_init=theta.tolist())
        steps = self.state.steps
        self.__init__(config, theta.size, seed=int(self.rng.integers(2**31)))
        self.state.steps = steps

    def stats(self) -> dict[str, float]:
        s = self.state
        return {"steps": float(s.steps), "round": float(s.round), "active": float(len(s.active)),
                "decided": float(s.winner >= 0)}

    def fingerprint(self) -> dict[str, Any]:
        """What a checkpoint must match to be this learner's."""
        return {"learner": "halving", "controllers": self.num_controllers, "grid_step": self.config.grid_step,
                "context": list(self.config.context)}

    def state_dict(self) -> dict[str, Any]:
        self.state.rng = self.rng.bit_generator.state
        self.state.fingerprint = self.fingerprint()
        if self.baseline is not None:
            self.state.baseline = self.baseline.state_dict()
        return asdict(self.state)

    def load_state_dict(self, state: dict[str, Any]) -> None:
        check_halving_state(state, self.num_controllers)  # every field, before anything changes
        restored = HalvingState(**state)
        check_fingerprint(self.fingerprint(), restored.fingerprint)
        if restored.block_length >= self.config.block:
            raise ValueError(f"checkpoint's block ({restored.block_length} ticks into it) does not fit this "
                             f"learner's blocks of {self.config.block} ticks")
        if (self.baseline is not None) != bool(restored.baseline):
            raise ValueError("checkpoint's context baseline does not match this learner's context setting")
        if self.baseline is not None:
            self.baseline.load_state_dict(restored.baseline)  # ValueError before anything changes
        self.state = restored
        if restored.rng:
            self.rng.bit_generator.state = restored.rng

    # --- the race ---------------------------------------------------------------
    def scores(self) -> np.ndarray:
        """J_hat per arm of A_0 (reward less baseline per scored tick); nan for an arm without a score."""
        s = self.state
        counts = np.asarray(s.counts, dtype=float)
        totals = np.asarray(s.sums, dtype=float)
        if self.baseline is not None:
            totals = totals - np.asarray(s.feature_sums, dtype=float).reshape(len(s.arms), -1) @ self.baseline.weights()
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(counts > 0, totals / np.maximum(counts, 1.0), np.nan)

    def _ranked(self, arms: Sequence[int]) -> list[int]:
        """`arms` best first (a tie keeps the grid's order)."""
        scores = self.scores()
        return sorted(arms, key=lambda a: (-scores[a], a))

    def _new_round(self) -> None:
        s = self.state
        repeats = self.config.blocks * 2 ** s.round
        s.schedule = [int(a) for _ in range(repeats) for a in self.rng.permutation(s.active)]

    def _end_round(self) -> None:
        s = self.state
        kept = max(1, math.ceil(self.config.keep * len(s.active)))
        s.active = self._ranked(s.active)[:kept]
        if len(s.active) == 1:
            s.winner = s.active[0]
            return
        s.round += 1
        self._new_round()
