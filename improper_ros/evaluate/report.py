"""Offline report of a mixer run: summary.json, report.md and PNG plots from a bag.

Works on any bag holding the mixer's topics (see ``run_data``); topics that
are absent just leave their metrics null and their plots out.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from improper_ros.evaluate import metrics, plots
from improper_ros.evaluate.policy_map import is_contextual_two_queue_run, plot_policy_map
from improper_ros.evaluate.recording_check import recording_check
from improper_ros.evaluate.run_data import RunData, load_run
from improper_ros.evaluate.strict_json import strict, write_json

DEFAULT_GAMMA = 0.9


def learned_mixture(run: RunData) -> tuple[np.ndarray, str]:
    """pi_theta_t per tick and where it came from: softmax(theta_t) of mixer/learning, or, in a bag
    without that topic, the sampling probabilities of mixer/probabilities (perturbed and restricted)."""
    if len(run.learned) and not np.all(np.isnan(run.learned)):
        return run.learned, "softmax(theta_t) from mixer/learning"
    return run.probabilities, "mixer/probabilities (no mixer/learning in the bag: the sampling probabilities)"


def summarise(run: RunData, gamma: float = DEFAULT_GAMMA) -> dict[str, Any]:
    """The numbers of summary.json (see write_report)."""
    count = len(run.controllers)
    mixture, source = learned_mixture(run)
    final = mixture[-1] if len(mixture) else np.zeros(0)
    sampled = run.probabilities[-1] if len(run.probabilities) else np.zeros(0)
    c_trajectory = metrics.c_t(mixture)
    usage = metrics.usage(run.selected, count)
    queues = run.state_positions if run.is_queue_state else np.zeros((0, 0))
    angles = run.state_positions[:, 1] if run.is_cartpole_state else np.zeros(0)
    return {
        "controllers": run.controllers,
        "topics": run.topics,
        "steps": int(len(run.selected)),
        "probability_messages": int(len(run.probabilities)),
        "final_probabilities": {n: float(p) for n, p in zip(run.controllers, final, strict=False)},
        "mixture_source": source,
        "last_sampling_probabilities": {n: float(p) for n, p in zip(run.controllers, sampled, strict=False)},
        "usage": {name: float(u) for name, u in zip(run.controllers, usage, strict=True)},
        "mean_reward": float(np.mean(run.rewards)) if len(run.rewards) else None,
        "gamma": gamma,
        "discounted_return": metrics.discounted_return(run.rewards, gamma) if len(run.rewards) else None,
        "c_t": float(c_trajectory[-1]) if len(c_trajectory) else None,
        "c_t_support": [run.controllers[i] for i in metrics.support(final)],
        "state_kind": "queues"
        if run.is_queue_state
        else "cartpole"
        if run.is_cartpole_state
        else ("other" if run.state_names else None),
        "mean_backlog": metrics.mean_backlog(queues) if run.is_queue_state else None,
        "upright_fraction": metrics.upright_fraction(angles) if run.is_cartpole_state else None,
        "diagnostics": metrics.diagnostic_counts(run.diagnostics) if run.diagnostics else None,
        "damage": run.damage,
    }


def _plots(run: RunData, summary: dict[str, Any], out_dir: Path) -> list[Path]:
    written = []
    mixture, source = learned_mixture(run)
    if len(mixture):
        written.append(
            plots.plot_probabilities(
                mixture,
                run.controllers,
                metrics.c_t(mixture),
                out_dir / "probabilities.png",
                title=f"Learned mixture: {source}",
            )
        )
    if len(run.selected) and run.controllers:
        usage = np.array([summary["usage"][n] for n in run.controllers])
        written.append(plots.plot_usage(usage, run.controllers, out_dir / "usage.png"))
    if run.is_queue_state and len(run.state_positions):
        written.append(plots.plot_queues(run.state_positions, run.state_names, out_dir / "backlog.png"))
    if is_contextual_two_queue_run(run):
        written.append(plot_policy_map(run, out_dir / "policy_map.png"))
    if run.is_cartpole_state and len(run.state_positions):
        written.append(
            plots.plot_pole_angle(run.state_positions[:, 1], metrics.UPRIGHT_ANGLE, out_dir / "pole_angle.png")
        )
    if len(run.rewards):
        written.append(plots.plot_reward(run.rewards, out_dir / "reward.png"))
    return written


def recording_line(check: dict[str, Any]) -> str:
    """One line on what the bag lost (evaluate/recording_check.py)."""
    checked = {name: entry for name, entry in check["topics"].items() if entry["lost"] is not None}
    if not checked:
        return "not checked: the bag holds neither the recorder's accounting nor a simulator's counts"
    recorded = sum(entry["recorded"] for entry in checked.values())
    verdict = "nothing lost" if check["complete"] else f"{check['lost']} messages lost"
    if not check["complete"] and not check["lost"]:
        verdict = "nothing lost so far, but the simulator's status does not say it finished"
    return f"{verdict} ({recorded} messages on {len(checked)} checked topics; {check['rule']})"


def _markdown(bag: Path, summary: dict[str, Any], images: list[Path]) -> str:
    def number(value: Any) -> str:
        return "n/a" if value is None else f"{value:.4g}"

    lines = [f"# Mixer run report: `{bag}`", ""]
    if summary["damage"]:
        lines += [f"**Bag is damaged; the report covers what was salvaged.** {summary['damage']}", ""]
    lines += [
        f"- ticks (mixer/selected): {summary['steps']}",
        f"- mean reward: {number(summary['mean_reward'])}",
        f"- discounted return (gamma={summary['gamma']}): {number(summary['discounted_return'])}",
        f"- c_t on pi_theta_t (final, support {', '.join(summary['c_t_support']) or 'none'}): "
        f"{number(summary['c_t'])}",
        f"- learned mixture: {summary['mixture_source']}; the probabilities each tick was sampled with stay "
        "in the bag (mixer/probabilities) for off-policy evaluation",
    ]
    if summary["mean_backlog"] is not None:
        lines.append(f"- mean backlog (last 20% of states): {number(summary['mean_backlog'])}")
    if summary["upright_fraction"] is not None:
        lines.append(f"- upright fraction (|theta| < 12 deg): {number(summary['upright_fraction'])}")
    if summary["diagnostics"]:
        for key, value in summary["diagnostics"].items():
            lines.append(f"- diagnostics {key}: {value:g}")
    if summary["recording"] is not None:
        lines.append(f"- recording: {recording_line(summary['recording'])}")
    lines += ["", "| controller | final learned mixture | last sampling probability | usage |", "|---|---|---|---|"]
    for name in summary["controllers"]:
        probability = summary["final_probabilities"].get(name)
        sampled = summary["last_sampling_probabilities"].get(name)
        lines.append(f"| {name} | {number(probability)} | {number(sampled)} | {number(summary['usage'].get(name))} |")
    lines.append("")
    lines += [f"![{image.stem}]({image.name})" for image in images]
    return "\n".join(lines) + "\n"


def write_report(
    bag_path: Path | str,
    out_dir: Path | str,
    gamma: float = DEFAULT_GAMMA,
    namespace: str | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Write ``report.md``, ``summary.json`` and PNG plots into ``out_dir``; return the summary.

    summary.json: ``steps`` (count of mixer/selected), ``final_probabilities``
    (the learned mixture softmax(theta_T) of the last mixer/learning message;
    ``mixture_source`` says when a bag without it falls back to mixer/probabilities),
    ``last_sampling_probabilities`` (the last mixer/probabilities message: what the
    last tick was sampled with, perturbed and restricted), ``usage`` (fraction of ticks each
    controller was selected), ``mean_reward``, ``discounted_return`` (sum of
    gamma^t r_t from the first reward; gamma default 0.9), ``c_t`` (final value
    of the running minimum of the smallest pi_theta_t on the final mixture's
    support, p > 0.01), ``mean_backlog`` (queue states only), ``upright_fraction``
    (cartpole only), ``diagnostics`` (stale/rejected counters), ``recording`` (per topic, the bag's
    count against its publishers', evaluate/recording_check.py) and ``damage``. summary.json is
    strict JSON: a value that is missing or not finite is null.
    """
    bag_path, out_dir = Path(bag_path), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    run = load_run(bag_path, namespace=namespace, progress=progress)
    summary = summarise(run, gamma)
    summary["recording"] = recording_check(bag_path, run.message_counts, run.diagnostics) if run.damage is None \
        else None
    images = _plots(run, summary, out_dir)
    summary["plots"] = [image.name for image in images]
    summary = strict(summary)
    write_json(out_dir / "summary.json", summary)
    (out_dir / "report.md").write_text(_markdown(bag_path, summary, images), encoding="utf-8")
    return summary
