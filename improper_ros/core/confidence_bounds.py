"""One-sided lower confidence bounds on a mean, from n independent samples.

- empirical_bernstein_lower: Maurer & Pontil (2009, Theorem 4) for samples in [0, b]: with
  probability at least 1 - delta,

      E[X] >= mean(X) - sqrt(2 ln(2/delta) Var_n(X) / n) - 7 b ln(2/delta) / (3 (n - 1)),

  Var_n the unbiased sample variance. This is the inequality of Thomas, Theocharous and Ghavamzadeh,
  "High Confidence Off-Policy Evaluation" (AAAI 2015, Theorem 1) with one truncation c for every
  sample (their (1/n^2) sum_{i,j} (Y_i - Y_j)^2 is 2 (n - 1) Var_n / n): it needs only independence
  and the range, so it holds for any distribution, and is conservative (the range term).
- truncated_lower: their Theorem 1 proper: samples X_i >= 0 of unknown, possibly huge range
  (importance-weighted returns) are truncated to Y_i = min(X_i, c); E[Y] <= E[X], so the bound on
  E[Y] in [0, c] bounds E[X]. `shift` moves samples of a known lower end (>= -shift) to >= 0 first.
- choose_truncation: c picked on a separate part of the data (their D_pre), the bound then computed
  on the rest, so the choice cannot make the bound optimistic.
- student_t_lower: mean - t_{1-delta, n-1} s / sqrt(n). Thomas, Theocharous and Ghavamzadeh,
  "High Confidence Policy Improvement" (ICML 2015) call policy improvement with it approximate
  HCPI: it assumes the sample mean is normal (the central limit theorem), needs no range, and is
  far tighter; its coverage is only approximately 1 - delta.
- look_delta: the k-th of repeated looks at growing data spends delta / (k (k + 1)) (these sum to
  delta): by the union bound, the chance that any look's bound is wrong stays below delta however
  many looks are made.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import stats

# candidate truncations of the importance-weighted samples (in units of their lower-end range)
TRUNCATIONS = (1.25, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0, 100.0)


def _checked(values: Sequence[float] | np.ndarray, delta: float) -> np.ndarray:
    x = np.asarray(values, dtype=float)
    if x.ndim != 1 or not np.all(np.isfinite(x)):
        raise ValueError("samples must be a 1-d array of finite numbers")
    if not 0.0 < delta < 1.0:
        raise ValueError(f"delta must be in (0, 1), got {delta}")
    return x


def empirical_bernstein_lower(values: Sequence[float] | np.ndarray, upper: float, delta: float,
                              count: int | None = None) -> float:
    """Lower bound on E[X] for samples in [0, upper] (Maurer & Pontil); -inf with fewer than 2 samples.

    `count` replaces n in both terms (choose_truncation predicts the bound a larger sample would give)."""
    x = _checked(values, delta)
    if upper <= 0.0:
        raise ValueError(f"the range's upper end must be positive, got {upper}")
    if np.any(x < 0.0) or np.any(x > upper):
        raise ValueError(f"samples must lie in [0, {upper}]")
    n = len(x) if count is None else count
    if len(x) < 2 or n < 2:
        return -math.inf
    log_term = math.log(2.0 / delta)
    variance = float(np.var(x, ddof=1))
    return float(np.mean(x)) - math.sqrt(2.0 * log_term * variance / n) - 7.0 * upper * log_term / (3.0 * (n - 1))


def truncated_lower(values: Sequence[float] | np.ndarray, truncation: float, delta: float, shift: float = 0.0,
                    count: int | None = None) -> float:
    """Lower bound on E[X] for samples X >= -shift, each truncated to at most `truncation` (HCOPE, Thm. 1)."""
    x = _checked(values, delta)
    if shift < 0.0 or truncation <= -shift:
        raise ValueError("need shift >= 0 and a truncation above -shift")
    if np.any(x < -shift - 1e-12):
        raise ValueError(f"samples must be at least {-shift}")
    y = np.clip(x, -shift, truncation) + shift  # in [0, truncation + shift]
    return empirical_bernstein_lower(y, truncation + shift, delta, count) - shift


def choose_truncation(values: Sequence[float] | np.ndarray, delta: float, shift: float = 0.0,
                      held_out_count: int = 2, truncations: Sequence[float] = TRUNCATIONS) -> tuple[float, float]:
    """(c, bound): c maximises on every third sample (from the first) the bound predicted for the other
    samples' count; the bound is then computed on those others alone. -inf with too few samples."""
    x = _checked(values, delta)
    choose, rest = x[::3], np.delete(x, np.arange(0, len(x), 3))
    if len(choose) < held_out_count or len(rest) < 2:
        return float(truncations[-1] * max(shift, 1.0)), -math.inf
    scale = max(shift, 1.0)  # truncations are in units of the samples' known lower range
    options = [t * scale for t in truncations]
    predicted = [truncated_lower(choose, c, delta, shift, count=len(rest)) for c in options]
    best = options[int(np.argmax(predicted))]
    return best, truncated_lower(rest, best, delta, shift)


def student_t_lower(values: Sequence[float] | np.ndarray, delta: float) -> float:
    """mean - t_{1-delta, n-1} s / sqrt(n) (approximate: the sample mean taken as normal); -inf for n < 2."""
    x = _checked(values, delta)
    n = len(x)
    if n < 2:
        return -math.inf
    return float(np.mean(x)) - float(stats.t.ppf(1.0 - delta, n - 1)) * float(np.std(x, ddof=1)) / math.sqrt(n)


def look_delta(delta: float, look: int) -> float:
    """The delta the `look`-th look (1, 2, ...) may spend: delta / (look (look + 1)), summing to delta."""
    if look < 1:
        raise ValueError(f"looks count from 1, got {look}")
    return delta / (look * (look + 1))
