"""Learn a mixture from recorded runs, off-policy: `improper-ros learn BAG... --out CHECKPOINT`.

    result = learn_from_bags(["runs/a/bag", "runs/b/bag"], out="learned.json")

Every bag is read and checked whole first (evaluate/logged_ticks.py): its ticks, the probabilities
each was drawn from, the reward that followed. The learner is a direct search: every mixture of a
simplex grid (`grid_step`) is scored by its steady-state value estimated from the logs
(evaluate/window_estimator.py: importance weights of the last `horizon` decisions, weighted
importance sampling), and the best the estimate vouches for (effective sample size at least
`min_ess`) is returned and written as a checkpoint the mixer loads as its own (algorithm `fixed`:
its FixedMixture state, checked by the same schema; run the mixer with `algorithm: fixed`, or use
the file as `guard_candidate`).

Refused, with one line (LearnRefused, a ValueError) and nothing written: a bag that is damaged or
truncated, one without logged probabilities, runs of different controllers, a controller the logs
never tried (no estimate can say what it would do), no candidate with enough effective sample
size, an output path that holds a file the package did not write.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from improper_ros.core.baselines import FixedMixture
from improper_ros.core.checkpoint import NotOurCheckpoint, check_replaceable, save_checkpoint
from improper_ros.core.mixer_core import MixerCore
from improper_ros.core.simplex_grid import simplex_grid
from improper_ros.evaluate.learn_report import report_folder_problem, write_learn_report
from improper_ros.evaluate.logged_ticks import LogError, LoggedTicks, load_logged_ticks
from improper_ros.evaluate.window_estimator import (
    DEFAULT_BOOTSTRAP,
    DEFAULT_HORIZON,
    DEFAULT_LEVEL,
    Run,
    estimate_window,
)

MIN_ESS = 30.0
METHOD = "search: simplex grid scored by windowed weighted importance sampling"


class LearnRefused(ValueError):
    """The bags cannot support a learned mixture, or the outputs cannot be written; str() says why in one line."""


@dataclass
class LearnedMixture:
    controllers: list[str]
    probabilities: list[float]
    result: dict[str, Any]  # what report.json holds
    checkpoint: Path | None
    report: Path | None


def default_grid_step(num_controllers: int) -> float:
    """0.01 for two controllers, 0.05 for three, 0.1 beyond (the grid grows as step^-(M-1))."""
    return {2: 0.01, 3: 0.05}.get(num_controllers, 0.1)


def autocorrelation_time(rewards: np.ndarray, max_lag: int = 5000) -> float:
    """Integrated autocorrelation time of a reward series (Sokal's window: stop at lag >= 5 tau)."""
    x = np.asarray(rewards, dtype=float) - np.mean(rewards)
    if len(x) < 3 or not np.any(x):
        return 1.0
    spectrum = np.fft.rfft(x, 2 * len(x))
    correlation = np.fft.irfft(spectrum * np.conj(spectrum))[: len(x)]
    correlation = correlation / correlation[0]
    tau = 1.0
    for lag in range(1, min(max_lag, len(x))):
        tau += 2.0 * correlation[lag]
        if lag >= 5.0 * tau:
            break
    return max(tau, 1.0)


def _load(bags: Sequence[Path | str], namespace: str | None, logging_mixture: Sequence[float] | None,
          progress: bool) -> list[LoggedTicks]:
    if not bags:
        raise LearnRefused("no bags given")
    logs = []
    for bag in tqdm(bags, desc="reading bags", unit="bag", disable=not progress or len(bags) < 2):
        try:
            logs.append(load_logged_ticks(bag, namespace, logging_mixture, progress))
        except LogError as error:
            raise LearnRefused(str(error)) from None
    first = logs[0]
    for log in logs[1:]:
        if log.controllers != first.controllers:
            raise LearnRefused(f"{log.source} mixes {log.controllers}, {first.source} {first.controllers}: "
                               "learn from runs of the same controllers")
    counts = np.bincount(np.concatenate([log.selected for log in logs]), minlength=len(first.controllers))
    never = [name for name, count in zip(first.controllers, counts, strict=True) if count == 0]
    if never:
        raise LearnRefused(f"controller {', '.join(never)} was never tried in {int(counts.sum())} ticks: "
                           "no estimate can say what a mixture using it would do")
    return logs


def _check_outputs(out: Path | None, report: Path | None) -> None:
    if out is not None:
        try:
            check_replaceable(out)
        except NotOurCheckpoint as error:
            raise LearnRefused(f"--out {out} {error}: it is not a checkpoint the package wrote, so it is "
                               "not overwritten") from None
    if report is not None:
        problem = report_folder_problem(report)
        if problem is not None:
            raise LearnRefused(f"report folder: {problem}; choose another with --report")


def learn_from_bags(
    bags: Sequence[Path | str],
    out: Path | str | None = None,
    *,
    report: Path | str | None = None,
    horizon: int = DEFAULT_HORIZON,
    grid_step: float | None = None,
    candidates: Sequence[Sequence[float]] | None = None,
    min_ess: float = MIN_ESS,
    level: float = DEFAULT_LEVEL,
    bootstrap: int = DEFAULT_BOOTSTRAP,
    seed: int = 0,
    namespace: str | None = None,
    logging_mixture: Sequence[float] | None = None,
    progress: bool = True,
) -> LearnedMixture:
    """The best mixture the logs vouch for; writes the checkpoint `out` and the report folder if given.

    horizon: K, decisions in each importance weight (a few times the time the system takes to forget its
    state). candidates: mixtures to score instead of the simplex grid of `grid_step`. logging_mixture:
    the fixed mixture of runs recorded without mixer/probabilities.
    """
    if horizon < 1 or min_ess <= 0 or not 0.0 < level < 1.0 or bootstrap < 1:
        raise LearnRefused("need horizon >= 1, min_ess > 0, level in (0, 1) and bootstrap >= 1")
    if logging_mixture is not None:
        mixture = np.asarray(logging_mixture, dtype=float)
        if mixture.ndim != 1 or not np.all(np.isfinite(mixture)) or np.any(mixture < 0) \
                or abs(mixture.sum() - 1.0) > 1e-6:
            raise LearnRefused(f"--logging-mixture {list(logging_mixture)} is not a probability vector "
                               "(non-negative numbers summing to 1)")
    out_path = None if out is None else Path(out)
    report_path = None if report is None else Path(report)
    _check_outputs(out_path, report_path)
    logs = _load(bags, namespace, logging_mixture, progress)
    controllers = logs[0].controllers
    m = len(controllers)
    if candidates is None:
        step = grid_step if grid_step is not None else default_grid_step(m)
        try:
            points = simplex_grid(m, step)
        except ValueError as error:
            raise LearnRefused(f"grid step {step}: {error}") from None
    else:
        points = [np.asarray(c, dtype=float) for c in candidates]
        if any(p.shape != (m,) or np.any(p < 0) or abs(p.sum() - 1.0) > 1e-6 for p in points):
            raise LearnRefused(f"every candidate must be {m} non-negative numbers summing to 1 "
                               f"({', '.join(controllers)})")
    runs = [Run(log.probabilities, log.selected, log.rewards) for log in logs]
    estimates = [estimate_window(runs, p, horizon, level, bootstrap, seed)
                 for p in tqdm(points, desc="scoring candidates", unit="mixture", disable=not progress)]
    rows = [{**e.as_dict(), "vouched": bool(e.ess >= min_ess and np.isfinite(e.value))} for e in estimates]
    vouched = [row for row in rows if row["vouched"]]
    best_ess = max((row["ess"] for row in rows), default=0.0)
    if not vouched:
        raise LearnRefused(f"effective sample size below {min_ess:g} for every candidate (at most {best_ess:.1f} over "
                           f"windows of {horizon} ticks): the logs cannot vouch for any mixture; record more, "
                           "closer to the mixtures wanted, or shorten --horizon")
    chosen = max(vouched, key=lambda row: row["value"])
    rewards = np.concatenate([log.rewards for log in logs])
    result = {
        "bags": [log.source for log in logs], "controllers": controllers, "ticks": int(sum(len(x) for x in logs)),
        "alignment": "; ".join(sorted({log.alignment for log in logs})), "method": METHOD, "horizon": horizon,
        "min_ess": min_ess, "level": level, "bootstrap": bootstrap, "seed": seed,
        "reward_autocorrelation_ticks": float(np.median([autocorrelation_time(log.rewards) for log in logs])),
        "logged_value": float(rewards.mean()), "vouched": len(vouched), "chosen": chosen, "candidates": rows,
        "checkpoint": None if out_path is None else str(out_path), "algorithm": "fixed",
    }
    written_report = None if report_path is None else write_learn_report(result, report_path)
    if out_path is not None:
        core = MixerCore(controllers, FixedMixture(chosen["candidate"], m), seed=seed)
        try:
            save_checkpoint(out_path, {**core.checkpoint("fixed"), "saved_at": time.time()})
        except NotOurCheckpoint as error:  # put there while this ran
            raise LearnRefused(f"--out {out_path} {error}: not overwritten") from None
    return LearnedMixture(controllers, list(chosen["candidate"]), result, out_path, written_report)
