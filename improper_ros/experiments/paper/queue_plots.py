"""PNG of learned probabilities over time: mean and standard deviation over seeds."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_probabilities(result: dict[str, Any], path: Path) -> None:
    steps = np.asarray(result["runs"][0]["steps"])
    probs = np.asarray([run["probabilities"] for run in result["runs"]])  # seeds x checkpoints x M
    fig, ax = plt.subplots(figsize=(7, 4))
    for m, name in enumerate(result["controllers"]):
        mean, std = probs[:, :, m].mean(axis=0), probs[:, :, m].std(axis=0)
        ax.plot(steps, mean, label=name)
        ax.fill_between(steps, mean - std, mean + std, alpha=0.2)
    best = result["runs"][0].get("best_fixed")
    if best is not None:
        ax.axhline(best[0], color="k", linestyle=":", label=f"best fixed pi({result['controllers'][0]})")
    ax.set_xlabel("tick")
    ax.set_ylabel("probability")
    ax.set_ylim(0, 1)
    ax.set_title(f"{result['algorithm']} at rates {result['rates']} ({len(result['runs'])} seeds)")
    ax.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
