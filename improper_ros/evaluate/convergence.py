"""The one convergence metric of the package: enter the band and hold it.

A run converges to a target mixture pi* at step c when max_m |pi_c(m) - pi*(m)| < tolerance
(0.05) at checkpoint c and at every later checkpoint of the phase: to the phase's end by default,
or for a stated `window` of steps after c. An entry in the phase's last tenth (LATE) is not
credited: it holds too little to tell convergence from a mixture that jitters in and out of the
band and happened to be inside when the phase ended. A run already inside the band when the
phase starts is not credited (hit None, started_inside True): a learner that never moves must
not "reach" a target it happened to start at. Tests, experiments, the CLI's JSON and
BENCHMARKS.md all use enter_and_hold, so "steps to the band" means the same thing everywhere.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

TOLERANCE = 0.05
LATE = 0.1  # entries in this last fraction of a phase are not credited


@dataclass(frozen=True)
class Convergence:
    hit: int | None  # steps from the phase's start to the checkpoint where the hold began; None: never
    started_inside: bool = False


def enter_and_hold(
    steps: Sequence[int],
    probabilities: np.ndarray | Sequence[Sequence[float]],
    target: Sequence[float],
    start: int = 0,
    end: int | None = None,
    window: int | None = None,
    tolerance: float = TOLERANCE,
) -> Convergence:
    """Steps from `start` until the mixture enters the band around `target` and holds it.

    Only checkpoints in [start, end] count (end None: to the last one). With `window` the hold
    must last `window` steps (or to the phase's end, if that comes first); without it, to the end.
    """
    steps_arr = np.asarray(steps)
    gap = np.abs(np.asarray(probabilities, dtype=float) - np.asarray(target, dtype=float)).max(axis=1)
    inside = gap < tolerance
    last = steps_arr[-1] if end is None else end
    phase = np.flatnonzero((steps_arr >= start) & (steps_arr <= last))
    if phase.size == 0:
        return Convergence(None)
    if inside[phase[0]]:
        return Convergence(None, started_inside=True)
    held = inside[phase]
    # entries late in the phase hold too little to count (the phase's last checkpoint among them)
    early = steps_arr[phase] < last - max(LATE * (last - start), 0) if last > start else np.zeros(phase.size, bool)
    early[-1] = False
    if window is None:
        # the first checkpoint from which every later one of the phase is inside
        suffix_inside = np.logical_and.accumulate(held[::-1])[::-1]
        first = np.flatnonzero(suffix_inside & early)
        return Convergence(int(steps_arr[phase[first[0]]] - start) if first.size else None)
    for position, index in enumerate(phase):
        if not (held[position] and early[position]):
            continue
        span = steps_arr[phase[position:]] <= min(last, steps_arr[index] + window)
        if held[position:][span].all():
            return Convergence(int(steps_arr[index] - start))
    return Convergence(None)


def median_steps(hits: Sequence[int | None]) -> float | None:
    """Median over runs, a run that never converged counting as infinite; None if that is the median."""
    if not hits:
        return None
    median = float(np.median([np.inf if h is None else h for h in hits]))
    return None if np.isinf(median) else median


def format_steps(value: float | None, budget: int) -> str:
    """A median steps-to-band for a table: the number, or "> budget" when the median run never held."""
    return f"> {budget:.3g}" if value is None else f"{value:.0f}"
