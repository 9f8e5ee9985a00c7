"""What a contextual mixture does over the state: pi(first controller | q0, q1) of a two-queue run, from its bag.

The bag holds, for every tick, the state s_t and the probabilities pi_Theta(. | s_t) the tick's
controller was drawn from (mixer/probabilities), so the map needs no checkpoint: each cell is the mean
pi of the ticks spent in that state, over the run's second half (the policy learned by then).
The mixer's diagnostics say whether the run was contextual (policy_dim, the d of Theta f(s), above 1).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from improper_ros.evaluate.plots import plot_heatmap
from improper_ros.evaluate.run_data import RunData

CELLS = 12  # queue lengths 0..11 on each axis; longer queues fall in the last row or column


def is_contextual_two_queue_run(run: RunData) -> bool:
    dims = [entry.get("policy_dim") for entry in run.diagnostics if entry.get("policy_dim")]
    return (bool(dims) and dims[-1] not in ("1", 1) and run.is_queue_state and len(run.state_names) == 2
            and len(run.probabilities) > 0 and len(run.state_positions) > 0)


def first_controller_map(run: RunData, cells: int = CELLS) -> np.ndarray:
    """cells x cells mean pi(controller 0) per (q0, q1) over the second half (NaN where never visited)."""
    ticks = min(len(run.probabilities), len(run.state_positions))
    half = slice(ticks // 2, ticks)
    states = np.clip(run.state_positions[half].astype(int), 0, cells - 1)
    pi = run.probabilities[half, 0]
    total, count = np.zeros((cells, cells)), np.zeros((cells, cells))
    np.add.at(total, (states[:, 0], states[:, 1]), pi)
    np.add.at(count, (states[:, 0], states[:, 1]), 1)
    with np.errstate(invalid="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def plot_policy_map(run: RunData, path: Path) -> Path:
    name = run.controllers[0] if run.controllers else "controller 0"
    q0, q1 = run.state_names
    return plot_heatmap(first_controller_map(run), f"pi({name} | {q0}, {q1}) as used, second half of the run",
                        q1, q0, path)
