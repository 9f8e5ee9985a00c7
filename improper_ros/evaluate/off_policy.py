"""Off-policy evaluation of a fixed mixture from a logged mixer run.

The mixer logs, every tick t, the probabilities pi_log,t it sampled with and the
index m_t it drew, so the importance ratio rho_t = pi_c(m_t) / pi_log,t(m_t) of
a candidate fixed mixture pi_c is exact: no behaviour policy has to be fitted.
When some controllers were stale the mixer sampled among the fresh ones only
and logged those renormalised probabilities (zero for the stale ones); the
candidate, run by the same mixer, would have done the same, so pi_c is
renormalised over the controllers with pi_log,t > 0 on that tick.

A run is one long trajectory. It is cut into n consecutive segments of L ticks
and each segment start is treated as the start of an episode. The estimand is

    V_L(pi_c) = E[ sum_{t<L} gamma^t r_t ],  s_0 ~ states at segment starts, m_t ~ pi_c,

with w_{i,t} = prod_{k<=t} rho_{i,k} the cumulative ratio of segment i:

- per-decision IS (PDIS): (1/n) sum_i sum_t gamma^t w_{i,t} r_{i,t}, unbiased;
- per-decision weighted IS (WIS): sum_t gamma^t sum_i w_{i,t} r_{i,t} / sum_i w_{i,t},
  biased but consistent and far less variable.

Truncation: V_L differs from the infinite-horizon value by gamma^L * |V(s_L)|,
bounded here by gamma^L * max|r| / (1 - gamma) with max|r| taken from the log
(0.9^50 is 0.5 %). Intervals are percentile bootstraps over segments (seeded),
which treats segments as independent: true when L is long compared with the
time the system takes to forget its state.

Effective sample size: ``ess`` = (sum_i w_{i,L})^2 / sum_i w_{i,L}^2 of the
full-segment weights. With discounting, step t enters the estimate scaled by
gamma^t (0.9^49 = 0.006), so ``ess`` judges terms that hardly matter and is
small for any candidate not close to the log. The warning instead uses
``discounted_ess``, the same ratio for u_i = sum_t gamma^t w_{i,t} / sum_t gamma^t,
the share segment i carries in PDIS (for a constant reward, Var(PDIS) is
proportional to Var(u)); it fires when that is below ``min_ess`` or
``min_ess_fraction`` of the segments. It also fires when ``mean_weight``, the
mean of u_i, is off 1 (its expectation under the log) by more than
``max_weight_bias``: the log then missed the rare segments that carry the
weight, and the sample ESS itself is overestimated.

Rewards are aligned with decisions by position: ``rewards[t]`` is the reward
that followed ``selected[t]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from improper_ros.core.importance import importance_ratios
from improper_ros.evaluate.checkpoint_candidate import candidate_probabilities
from improper_ros.evaluate.run_data import RunData, load_run

DEFAULT_SEGMENT = 50
DEFAULT_GAMMA = 0.9
DEFAULT_LEVEL = 0.95
DEFAULT_BOOTSTRAP = 2000
MIN_ESS = 30.0
MIN_ESS_FRACTION = 0.05
MAX_WEIGHT_BIAS = 0.2


@dataclass
class OffPolicyEstimate:
    """Estimates of V_L for one candidate mixture; intervals are (low, high)."""

    candidate: list[float]
    segments: int
    segment_length: int
    gamma: float
    level: float
    pdis: float
    pdis_interval: tuple[float, float]
    wis: float
    wis_interval: tuple[float, float]
    ess: float
    discounted_ess: float
    mean_weight: float
    truncation_bias_bound: float
    warning: str | None

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _segments(values: np.ndarray, length: int) -> np.ndarray:
    count = len(values) // length
    return values[: count * length].reshape(count, length)


def _ess(weights: np.ndarray) -> np.ndarray:
    """(sum w)^2 / sum w^2 along axis 0 (0 where every weight is 0)."""
    squares = np.sum(weights**2, axis=0)
    return np.divide(np.sum(weights, axis=0) ** 2, squares, out=np.zeros_like(squares), where=squares > 0.0)


def _wis(weighted_rewards: np.ndarray, weights: np.ndarray, discounts: np.ndarray) -> np.ndarray:
    """Per-decision WIS from per-step sums over segments (last axis = step); NaN if a step has no weight."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.sum(discounts * weighted_rewards / weights, axis=-1)


def estimate(
    probabilities: np.ndarray,
    selected: np.ndarray,
    rewards: np.ndarray,
    candidate: Sequence[float],
    segment_length: int = DEFAULT_SEGMENT,
    gamma: float = DEFAULT_GAMMA,
    level: float = DEFAULT_LEVEL,
    bootstrap: int = DEFAULT_BOOTSTRAP,
    seed: int = 0,
    min_ess: float = MIN_ESS,
    min_ess_fraction: float = MIN_ESS_FRACTION,
    max_weight_bias: float = MAX_WEIGHT_BIAS,
) -> OffPolicyEstimate:
    """PDIS and WIS estimates of V_L(candidate) from T logged ticks.

    ``probabilities`` (T x M) are the logged pi_log,t, ``selected`` (T) the drawn
    indices, ``rewards`` (T) the rewards that followed; ``candidate`` (M) is
    pi_c, or (T x M) pi_c(. | s_t) of a contextual candidate at each logged state
    (its estimate's ``candidate`` is then the mean over the ticks). Ticks past
    the last full segment are dropped, and so is any segment holding a NaN row
    (the controller set changed mid-run).
    """
    probabilities = np.asarray(probabilities, dtype=float)
    selected = np.asarray(selected, dtype=int)
    rewards = np.asarray(rewards, dtype=float)
    pi_c = np.asarray(candidate, dtype=float)
    if probabilities.ndim != 2 or len(selected) != len(probabilities) or len(rewards) != len(probabilities):
        raise ValueError("need probabilities (T x M), selected (T) and rewards (T) of the same length T")
    if pi_c.shape not in ((probabilities.shape[1],), probabilities.shape):
        raise ValueError(f"candidate needs {probabilities.shape[1]} probabilities, got {pi_c.size}")
    if np.any(pi_c < 0) or not np.allclose(pi_c.sum(axis=-1), 1.0, atol=1e-6):
        raise ValueError("candidate probabilities must be non-negative and sum to 1")
    if segment_length < 1 or not 0.0 <= gamma <= 1.0 or not 0.0 < level < 1.0:
        raise ValueError("need segment_length >= 1, gamma in [0, 1] and level in (0, 1)")
    if len(selected) and (selected.min() < 0 or selected.max() >= probabilities.shape[1]):
        raise ValueError("selected indices outside the controller range")

    complete = np.all(np.isfinite(probabilities), axis=1)
    usable = complete.copy()
    usable[complete] = probabilities[complete, selected[complete]] > 0.0
    valid = _segments(usable, segment_length).all(axis=1)
    ratios = np.ones(len(selected))
    ratios[usable] = importance_ratios(probabilities[usable], selected[usable], pi_c if pi_c.ndim == 1 else
                                       pi_c[usable])
    if pi_c.ndim == 2:
        pi_c = pi_c.mean(axis=0)  # what the report shows of a contextual candidate
    weights = np.cumprod(_segments(ratios, segment_length)[valid], axis=1)
    segment_rewards = _segments(rewards, segment_length)[valid]
    count = len(weights)
    discounts = gamma ** np.arange(segment_length)
    largest_reward = float(np.max(np.abs(segment_rewards))) if count else 0.0
    bias_bound = gamma**segment_length * largest_reward / (1.0 - gamma) if gamma < 1.0 else float("inf")
    nan_pair = (float("nan"), float("nan"))
    if count == 0:
        return OffPolicyEstimate(
            pi_c.tolist(), 0, segment_length, gamma, level, float("nan"), nan_pair, float("nan"), nan_pair,
            0.0, 0.0, float("nan"), bias_bound, f"no complete segment of {segment_length} ticks in the log",
        )

    weighted = weights * segment_rewards
    per_segment = weighted @ discounts
    pdis = float(per_segment.mean())
    wis = float(_wis(weighted.sum(axis=0), weights.sum(axis=0), discounts))

    # Resampling segments with replacement = multinomial counts per segment.
    counts = np.random.default_rng(seed).multinomial(count, np.full(count, 1.0 / count), size=bootstrap)
    pdis_draws = counts @ per_segment / count
    wis_draws = _wis(counts @ weighted, counts @ weights, discounts)
    tails = 100 * np.array([(1 - level) / 2, (1 + level) / 2])
    pdis_interval = tuple(float(x) for x in np.percentile(pdis_draws, tails))
    finite = wis_draws[np.isfinite(wis_draws)]  # a resample whose weights all vanish at some step has no WIS
    wis_interval = tuple(float(x) for x in np.percentile(finite, tails)) if len(finite) else nan_pair

    ess = float(_ess(weights[:, -1]))
    shares = weights @ discounts / discounts.sum()
    discounted_ess = float(_ess(shares))
    mean_weight = float(shares.mean())
    threshold = max(min_ess, min_ess_fraction * count)
    warnings = []
    if discounted_ess < threshold:
        warnings.append(
            f"effective sample size {discounted_ess:.1f} of {count} segments is below {threshold:.0f}: "
            "the candidate is too far from the logging mixture to trust these estimates"
        )
    if abs(mean_weight - 1.0) > max_weight_bias:
        warnings.append(
            f"importance weights average {mean_weight:.2f}, not 1: the log rarely does what the candidate does"
        )
    uncovered = pi_c[np.all(~(probabilities[complete] > 0.0), axis=0)].sum() if complete.any() else 0.0
    if uncovered > 0.0:
        warnings.append(
            f"the candidate puts {uncovered:.3g} on controllers the log never sampled from; "
            "the estimate is of the candidate renormalised over the others"
        )
    return OffPolicyEstimate(
        candidate=pi_c.tolist(),
        segments=count,
        segment_length=segment_length,
        gamma=gamma,
        level=level,
        pdis=pdis,
        pdis_interval=pdis_interval,
        wis=wis,
        wis_interval=wis_interval,
        ess=ess,
        discounted_ess=discounted_ess,
        mean_weight=mean_weight,
        truncation_bias_bound=bias_bound,
        warning="; ".join(warnings) or None,
    )


def estimate_run(run: RunData, candidates: Sequence[Sequence[float]], checkpoints: Sequence[Path | str] = (),
                 **options: Any) -> list[OffPolicyEstimate]:
    """Estimate every candidate, then every checkpoint's policy, from a loaded run; topics of unequal
    length are cut to the shortest (the states too, for a checkpoint)."""
    ticks = min(len(run.probabilities), len(run.selected), len(run.rewards))
    if checkpoints:
        ticks = min(ticks, len(run.state_positions))
    policies = [candidate_probabilities(path, run.controllers, run.state_positions[:ticks]) for path in checkpoints]
    return [
        estimate(run.probabilities[:ticks], run.selected[:ticks], run.rewards[:ticks], candidate, **options)
        for candidate in [*candidates, *policies]
    ]


def estimate_bag(
    bag: Path | str,
    candidates: Sequence[Sequence[float]],
    namespace: str | None = None,
    progress: bool = True,
    checkpoints: Sequence[Path | str] = (),
    **options: Any,
) -> dict[str, Any]:
    """Load ``bag`` and estimate every candidate and checkpoint (``evaluate --candidate``,
    ``--candidate-checkpoint``); the JSON-ready result, each estimate labelled."""
    run = load_run(bag, namespace=namespace, progress=progress)
    if run.probabilities.size == 0 or len(run.selected) == 0 or len(run.rewards) == 0:
        missing = [t for t, a in (("mixer/probabilities", run.probabilities), ("mixer/selected", run.selected),
                                  ("reward", run.rewards)) if len(a) == 0]
        raise ValueError(f"the bag has no {', '.join(missing)} messages: off-policy evaluation needs all three")
    return {
        "controllers": run.controllers,
        "ticks": int(min(len(run.probabilities), len(run.selected), len(run.rewards))),
        "damage": run.damage,
        "estimates": [{**e.as_dict(), "label": label} for e, label in zip(
            estimate_run(run, candidates, checkpoints, **options),
            [" ".join(f"{p:g}" for p in c) for c in candidates] + [f"checkpoint {p}" for p in checkpoints],
            strict=True)],
    }
