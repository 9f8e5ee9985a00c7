"""The report of `improper-ros learn`: report.md, report.json and candidates.png in a folder of its own.

The folder is the package's: it may be written only when it does not exist, is empty, or holds a
report.json this module wrote (its `format` field). Anything else there is a user's, and the
report refuses the folder rather than overwrite it (check_report_folder, called before anything is
written).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from improper_ros.evaluate.strict_json import write_json  # noqa: E402

REPORT_FORMAT = "improper_ros/learn_report/1"
FILES = ("report.md", "report.json", "candidates.png")
SHOWN = 30  # candidates on the plot and in the table (the best by estimate)


def report_folder_problem(folder: Path) -> str | None:
    """Why the report may not be written to `folder` (None: it may)."""
    if not folder.exists():
        return None
    if not folder.is_dir():
        return f"{folder} exists and is not a folder"
    entries = {entry.name for entry in folder.iterdir()}
    if not entries:
        return None
    try:
        ours = json.loads((folder / "report.json").read_text(encoding="utf-8")).get("format") == REPORT_FORMAT
    except (OSError, ValueError, AttributeError):
        ours = False
    if not ours:
        return f"{folder} holds files that are not an improper-ros learn report"
    others = sorted(entries - set(FILES))
    if others:
        return f"{folder} holds files the report did not write ({', '.join(others[:3])})"
    return None


def plot_candidates(result: dict[str, Any], path: Path) -> Path:
    """Estimated value and interval of the vouched candidates (the best SHOWN), the chosen one marked."""
    rows = sorted((c for c in result["candidates"] if c["vouched"]), key=lambda c: -c["value"])[:SHOWN]
    chosen = result["chosen"]["candidate"]
    figure, axis = plt.subplots(figsize=(9, max(3.0, 0.25 * len(rows) + 1.5)))
    y = np.arange(len(rows))
    values = np.array([c["value"] for c in rows])
    low = np.array([c["interval"][0] for c in rows])
    high = np.array([c["interval"][1] for c in rows])
    colours = ["tab:red" if np.allclose(c["candidate"], chosen) else "tab:blue" for c in rows]
    axis.errorbar(values, y, xerr=[values - low, high - values], fmt="none", ecolor="grey", capsize=3)
    axis.scatter(values, y, c=colours, zorder=3)
    axis.set_yticks(y, [" ".join(f"{p:.2f}" for p in c["candidate"]) for c in rows])
    axis.invert_yaxis()
    level = round(100 * result["level"])
    axis.set(xlabel=f"estimated mean reward per tick (horizon {result['horizon']} ticks), {level} % interval",
             ylabel="candidate (" + ", ".join(result["controllers"]) + ")",
             title=f"candidates with ESS >= {result['min_ess']:g} (red: chosen)")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def _markdown(result: dict[str, Any]) -> str:
    chosen = result["chosen"]
    level = round(100 * result["level"])
    lines = [
        "# improper-ros learn",
        "",
        f"Bags: {', '.join(result['bags'])} ({result['ticks']} ticks; {result['alignment']}).",
        f"Controllers: {', '.join(result['controllers'])}; method: {result['method']} over {len(result['candidates'])} "
        f"candidate mixtures, horizon K = {result['horizon']} ticks (the rewards' autocorrelation time: "
        f"{result['reward_autocorrelation_ticks']:.0f} ticks).",
        "",
        f"Chosen: **{' '.join(f'{p:.3f}' for p in chosen['candidate'])}**, estimated value {chosen['value']:.6g} "
        f"[{chosen['interval'][0]:.6g}, {chosen['interval'][1]:.6g}] ({level} %), ESS {chosen['ess']:.1f} of "
        f"{chosen['windows']} windows.",
        f"Logging mixtures' own value (weights 1): {result['logged_value']:.6g}.",
        f"Vouched for: {result['vouched']} of {len(result['candidates'])} candidates (ESS >= {result['min_ess']:g}).",
        "",
        "![candidates](candidates.png)",
        "",
        f"| candidate | value | {level} % interval | ESS | windows |",
        "|---|---|---|---|---|",
    ]
    rows = sorted((c for c in result["candidates"] if c["vouched"]), key=lambda c: -c["value"])[:SHOWN]
    for c in rows:
        lines.append(f"| {' '.join(f'{p:.3f}' for p in c['candidate'])} | {c['value']:.6g} | "
                     f"[{c['interval'][0]:.6g}, {c['interval'][1]:.6g}] | {c['ess']:.1f} | {c['windows']} |")
    return "\n".join(lines) + "\n"


def write_learn_report(result: dict[str, Any], folder: Path) -> Path:
    """Write the three files (the folder was checked by report_folder_problem); returns report.md's path."""
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / "report.json", {"format": REPORT_FORMAT, **result})
    plot_candidates(result, folder / "candidates.png")
    report = folder / "report.md"
    report.write_text(_markdown(result), encoding="utf-8")
    return report
