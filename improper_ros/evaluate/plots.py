"""PNG plots of a run (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

MAX_POINTS = 4000  # thin long runs: a 20,000-tick line looks the same and draws 5x faster


def _thin(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    step = max(1, len(values) // MAX_POINTS)
    ticks = np.arange(0, len(values), step)
    return ticks, values[::step]


def _save(figure: plt.Figure, path: Path) -> Path:
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def plot_probabilities(probabilities: np.ndarray, controllers: list[str], c_t: np.ndarray, path: Path,
                       title: str = "Mixture probabilities") -> Path:
    figure, axis = plt.subplots(figsize=(8, 4))
    ticks, thinned = _thin(probabilities)
    for index, name in enumerate(controllers):
        axis.plot(ticks, thinned[:, index], label=name)
    ticks, thinned_c = _thin(c_t)
    axis.plot(ticks, thinned_c, "k--", linewidth=1, label="c_t")
    axis.set(xlabel="tick", ylabel="probability", ylim=(-0.02, 1.02), title=title)
    axis.legend(loc="best")
    return _save(figure, path)


def plot_queues(queue_lengths: np.ndarray, names: list[str], path: Path) -> Path:
    figure, axis = plt.subplots(figsize=(8, 4))
    ticks, thinned = _thin(queue_lengths)
    for index, name in enumerate(names):
        axis.plot(ticks, thinned[:, index], linewidth=1, label=name)
    axis.plot(ticks, np.nansum(thinned, axis=1), "k", linewidth=1.5, label="total")
    axis.set(xlabel="state message", ylabel="queue length", title="Backlog")
    axis.legend(loc="best")
    return _save(figure, path)


def plot_pole_angle(angles: np.ndarray, limit: float, path: Path) -> Path:
    figure, axis = plt.subplots(figsize=(8, 4))
    ticks, thinned = _thin(angles)
    axis.plot(ticks, thinned, linewidth=1)
    for sign in (-1, 1):
        axis.axhline(sign * limit, color="r", linestyle=":", linewidth=1)
    axis.set(xlabel="state message", ylabel="theta (rad)", title="Pole angle")
    return _save(figure, path)


def plot_usage(usage: np.ndarray, controllers: list[str], path: Path) -> Path:
    figure, axis = plt.subplots(figsize=(6, 3.5))
    axis.bar(controllers, usage)
    axis.set(ylabel="fraction of ticks", ylim=(0, 1), title="Controller usage")
    return _save(figure, path)


def plot_reward(rewards: np.ndarray, path: Path) -> Path:
    figure, axis = plt.subplots(figsize=(8, 4))
    ticks, thinned = _thin(rewards)
    axis.plot(ticks, thinned, linewidth=0.8, label="reward")
    window = max(1, len(rewards) // 50)
    if len(rewards) >= window > 1:
        smooth = np.convolve(rewards, np.ones(window) / window, mode="valid")
        ticks, thinned = _thin(smooth)
        axis.plot(ticks + window - 1, thinned, "k", linewidth=1.5, label=f"mean of {window}")
    axis.set(xlabel="reward message", ylabel="reward", title="Reward")
    axis.legend(loc="best")
    return _save(figure, path)


def plot_heatmap(values: np.ndarray, title: str, x_label: str, y_label: str, path: Path) -> Path:
    """values[row, column] in [0, 1], NaN cells left blank; the last row and column hold everything beyond."""
    figure, axis = plt.subplots(figsize=(6, 5))
    image = axis.imshow(np.ma.masked_invalid(values), origin="lower", cmap="viridis", vmin=0.0, vmax=1.0)
    figure.colorbar(image, ax=axis)
    axis.set_title(title)
    axis.set_xlabel(f"{x_label} (last column: >= {values.shape[1] - 1})")
    axis.set_ylabel(f"{y_label} (last row: >= {values.shape[0] - 1})")
    return _save(figure, path)
