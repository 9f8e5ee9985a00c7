"""One PNG per case: mixture mean +/- std over trials (both variants) and c_t."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _probabilities(ax: Any, block: dict[str, Any], names: list[str], title: str) -> None:
    steps = np.asarray(block["steps"])
    mean, std = np.asarray(block["mean"]), np.asarray(block["std"])
    for m, name in enumerate(names):
        ax.plot(steps, mean[:, m], label=name)
        ax.fill_between(steps, mean[:, m] - std[:, m], mean[:, m] + std[:, m], alpha=0.2)
    ax.set_ylim(0, 1)
    ax.set_ylabel("pi(m)")
    ax.set_title(f"{title} ({block['trials']} trials)", fontsize=9)
    ax.legend(fontsize=7)


def plot_case(result: dict[str, Any], path: Path) -> None:
    case = result["case"]
    names = list(case["controllers"])
    fig, axes = plt.subplots(3, 1, figsize=(7, 9))
    _probabilities(axes[0], result["default"], names, "default variant")
    _probabilities(axes[1], result["paper"], names, "paper hyperparameters")
    for variant, style in (("default", "-"), ("paper", "--")):
        block = result[variant]
        axes[2].plot(block["steps"], block["c_t"], style, label=f"c_t ({variant})")
        axes[2].axhline(block["c_T"], linestyle=":", color="C1" if variant == "paper" else "C0",
                        label=f"c^T ({variant}) = {block['c_T']:.3f}")
    axes[2].set_ylabel("min prob. on supp(pi*)")
    axes[2].set_xlabel("environment step")
    axes[2].legend(fontsize=7)
    for ax in axes[:2]:
        for target in set(case["target"]):
            ax.axhline(target, color="k", linestyle=":", linewidth=0.8)
    for phase in result.get("phases", [])[1:]:  # switches, on the default variant's whole-schedule axis
        axes[0].axvline(phase["start"], color="grey", linestyle="--", linewidth=0.8)
    fig.suptitle(f"{case['title']} [{case['figure']}]", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
