"""The guarded switch: run the trusted mixture until a high-confidence bound says a candidate is better.

High-confidence policy improvement (Thomas, Theocharous and Ghavamzadeh, ICML 2015) with the
mixer's own log. While the guard holds, the mixer samples from the trusted mixture pi_t (a fixed
mixture, or one controller with a little exploration) and logs the probabilities each tick used, so
the candidate pi_c's importance ratios rho = pi_c(m | s) / pi_used(m) are exact (core/importance.py).

Transitions are cut into segments of L consecutive ticks (a tick missing, an override's or a held
one, starts a new segment); segment i gives, with rewards scaled into [0, 1] by the reward range
[low, high] (r' = (r - low) / (high - low); the mixer rejects rewards outside reward_limits, so
every learned reward is inside),

    G_i = (1/L) sum_t r'_{i,t}                        the trusted mixture's own value (on-policy),
    D_i = (1/L) sum_t (w_{i,t} - 1) (r'_{i,t} - b),   w_{i,t} = prod_{k<=t} rho_{i,k} (per-decision IS),
    E[D_i] = V_L(pi_c) - V_L(pi_t)                    for any constant b, as E[w_{i,t}] = 1 under pi_t.

V_L is the mean reward per tick over L ticks from the states the trusted mixture visits. The test
is on the pair: D_i holds both values of the same segment, so the noise they share cancels, and a
lower bound on E[D] > 0 is a claim about the candidate against the trusted mixture itself (a lower
bound on V(pi_c) compared with an estimate of V(pi_t) would not hold with the stated confidence).
The baseline b is a control variate: with b = 0, D_i = X_i - G_i (X_i the candidate's per-decision
IS value) is at least -1, which the concentration bound needs; the weights' own noise then enters
scaled by the reward's level r'. The t bound needs no lower end and takes b = the mean r' of the
look, so only the reward's variation about it is scaled by the weights' noise (on the queues this
narrows the bound some thirty-fold).

A look every `period` ticks uses the segments of the latest `window` ticks; look k spends
delta_k = delta / (k (k + 1)) of delta = 1 - confidence (core/confidence_bounds.look_delta), so the
chance that a truly worse candidate is ever switched in stays below delta over any number of looks.
Bounds (`bound`):

- empirical_bernstein (default): HCOPE's concentration inequality on the D_i truncated at c, c
  chosen on every third segment and the bound computed on the others (truncated_lower). It assumes
  only that segments are independent: true when L is long against the time the system takes to
  forget its state.
- student_t: approximate HCPI, mean(D) - t s / sqrt(n): it also assumes the mean of the D_i normal.

A look switches when its lower bound on E[D] is above 0; the mixer then runs the candidate for
good, and the guard makes no more looks. Reported per look (GuardLook): the bound on the candidate's
value, trusted value + bound on E[D], and the trusted value mean(G), in reward units per tick.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from improper_ros.core.confidence_bounds import choose_truncation, look_delta, student_t_lower
from improper_ros.core.importance import importance_ratios

GUARD_BOUNDS = ("empirical_bernstein", "student_t")
SWITCH_GUARDS = ("none", "ope_lower_bound")

CandidatePolicy = Callable[[np.ndarray], np.ndarray]  # state -> pi_c(. | state)


@dataclass(frozen=True)
class GuardSettings:
    confidence: float = 0.95
    window: int = 5000  # ticks of the trusted mixture's transitions a look uses (the latest)
    period: int = 500  # ticks between looks
    segment: int = 50  # L, ticks per segment
    bound: str = "empirical_bernstein"
    reward_low: float = -1.0
    reward_high: float = 0.0

    def check(self) -> GuardSettings:
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"guard_confidence must be in (0, 1), got {self.confidence}")
        if self.segment < 1 or self.period < 1 or self.window < 2 * self.segment:
            raise ValueError(f"need guard_segment >= 1, guard_period >= 1 and guard_window >= 2 guard_segment "
                             f"(two segments), got {self.segment}, {self.period}, {self.window}")
        if self.bound not in GUARD_BOUNDS:
            raise ValueError(f"guard_bound {self.bound!r} is not one of {', '.join(GUARD_BOUNDS)}")
        if not (math.isfinite(self.reward_low) and math.isfinite(self.reward_high)
                and self.reward_low < self.reward_high):
            raise ValueError(f"the guard needs a reward range low < high, got [{self.reward_low}, {self.reward_high}]")
        return self


@dataclass
class GuardLook:
    """One decision of the guard, as mixer/guard says it."""

    look: int
    tick: int
    candidate: str
    segments: int
    bound: float  # lower bound on the candidate's value (reward per tick)
    trusted_value: float  # the trusted mixture's value, mean reward per tick over the segments
    estimate: float  # the trusted value plus mean(D): the candidate's estimated value (reward per tick)
    difference_bound: float  # lower bound on V(candidate) - V(trusted)
    delta: float  # what this look spends
    ess: float  # effective sample size of the segments' weights (of `segments`)
    switched: bool
    reason: str

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def segment_differences(ratios: np.ndarray, scaled_rewards: np.ndarray,
                        baseline: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(D, G) per segment from n x L ratios and rewards in [0, 1]: G_i = mean_t r'_{i,t},
    D_i = mean_t (w_{i,t} - 1) (r'_{i,t} - baseline) with w_{i,t} = prod_{k<=t} rho_{i,k}."""
    weights = np.cumprod(ratios, axis=1)
    return ((weights - 1.0) * (scaled_rewards - baseline)).mean(axis=1), scaled_rewards.mean(axis=1)


def difference_lower_bound(differences: np.ndarray, delta: float, bound: str) -> float:
    """Lower bound on E[D] (D >= -1) at level 1 - delta: empirical_bernstein or student_t."""
    if bound == "student_t":
        return student_t_lower(differences, delta)
    return choose_truncation(differences, delta, shift=1.0)[1]


def share_ess(ratios: np.ndarray) -> float:
    """(sum u)^2 / sum u^2 of u_i = mean_t w_{i,t}, the share of segment i in X (0 if all vanish)."""
    shares = np.cumprod(ratios, axis=1).mean(axis=1)
    squares = float(np.sum(shares**2))
    return float(np.sum(shares) ** 2 / squares) if squares > 0.0 else 0.0


def guard_look(look: int, tick: int, label: str, segments: list[tuple[np.ndarray, ...]],
               candidate: CandidatePolicy, settings: GuardSettings) -> GuardLook:
    """Look number `look` at the segments (states, controllers, probabilities, rewards; L rows each)."""
    delta = look_delta(1.0 - settings.confidence, look)
    span = settings.reward_high - settings.reward_low
    if len(segments) < 2:
        return GuardLook(look, tick, label, len(segments), -math.inf, math.nan, math.nan, -math.inf, delta, 0.0,
                         False, f"{len(segments)} complete segment(s) of {settings.segment} ticks: need 2")
    states = np.concatenate([s[0] for s in segments])
    controllers = np.concatenate([s[1] for s in segments])
    probabilities = np.concatenate([s[2] for s in segments])
    rewards = np.concatenate([s[3] for s in segments])
    pi_c = np.array([candidate(state) for state in states])
    shape = (len(segments), settings.segment)
    ratios = importance_ratios(probabilities, controllers, pi_c).reshape(shape)
    scaled = np.clip((rewards - settings.reward_low) / span, 0.0, 1.0).reshape(shape)
    baseline = float(scaled.mean()) if settings.bound == "student_t" else 0.0
    differences, trusted = segment_differences(ratios, scaled, baseline)
    lower = difference_lower_bound(differences, delta, settings.bound)
    trusted_value = settings.reward_low + span * float(trusted.mean())
    switched = bool(lower > 0.0)
    level = f"{100 * (1 - delta):.4g} %"
    reason = (f"the candidate's {level} lower bound is above the trusted value: switched" if switched else
              f"the candidate's {level} lower bound is not above the trusted value: keeping the trusted mixture")
    return GuardLook(look, tick, label, len(segments), trusted_value + span * lower, trusted_value,
                     trusted_value + span * float(differences.mean()), span * lower, delta, share_ess(ratios),
                     switched, reason)


class SwitchGuard:
    """Feeds on the trusted mixture's transitions; says what to sample from, and when it switched."""

    def __init__(self, trusted: np.ndarray, candidate: CandidatePolicy, label: str, settings: GuardSettings) -> None:
        self.trusted = np.asarray(trusted, dtype=float)
        if self.trusted.ndim != 1 or np.any(self.trusted < 0) or abs(self.trusted.sum() - 1.0) > 1e-6:
            raise ValueError(f"the trusted mixture must be probabilities summing to 1, got {list(self.trusted)}")
        self.candidate = candidate
        self.label = label
        self.settings = settings.check()
        self.switched = False
        self.refusal: str | None = None  # why the candidate cannot be used: the trusted mixture stays, no looks
        self.looks = 0
        self.last_look: GuardLook | None = None
        self._segments: deque[tuple[np.ndarray, ...]] = deque(maxlen=settings.window // settings.segment)
        self._open: list[tuple[np.ndarray, int, np.ndarray, float]] = []
        self._last_tick: int | None = None
        self._observed = 0

    def refuse(self, reason: str) -> None:
        """The candidate turned out unusable: keep the trusted mixture for good, and make no looks."""
        self.refusal = reason

    def probabilities(self, state: np.ndarray | None) -> np.ndarray:
        """What the mixer samples from: the trusted mixture until the switch, the candidate's after."""
        if self.switched:
            return self.candidate(state)
        return self.trusted

    def observe(self, tick: int, state: np.ndarray, controller: int, probs_used: np.ndarray,
                reward: float) -> GuardLook | None:
        """One transition of the trusted mixture (tick of its state); the look it completed, if any."""
        if self.switched or self.refusal is not None:
            return None
        if self._last_tick is not None and tick != self._last_tick + 1:
            self._open = []  # a gap (override, held or rejected tick): the segment is not L consecutive ticks
        self._last_tick = tick
        self._open.append((np.asarray(state, dtype=float), int(controller), np.asarray(probs_used, dtype=float),
                           float(reward)))
        if len(self._open) == self.settings.segment:
            states, controllers, probs, rewards = zip(*self._open, strict=True)
            self._segments.append((np.array(states), np.array(controllers), np.array(probs), np.array(rewards)))
            self._open = []
        self._observed += 1
        if self._observed % self.settings.period:
            return None
        self.looks += 1
        self.last_look = guard_look(self.looks, tick, self.label, list(self._segments), self.candidate, self.settings)
        self.switched = self.last_look.switched
        return self.last_look
