"""Slots/s of the queue demo through ROS and CPU per process per slot: one code tree against another.

The graph is `make demo`'s (experiments/demos/queue_demo.start_queue_graph):
recorder, serve0, serve1, the mixer and queue_sim as processes over DDS.
Each variant is a code tree the node processes import (PYTHONPATH):
"after" is this checkout, "before" is `git archive` of a baseline commit
(default BASELINE_REF, main before issue 12's throughput work), so both run
in one invocation of this script, in interleaved rounds that share the
machine's drift (these are shared 2-core VMs).

Per round and variant: the slots' wall time is taken from queue_sim's own log
stamps ("starting" to "finished"), and each process's CPU (user + system,
its DDS threads included, from /proc/<pid>/stat) over that window. The bag's
per-topic counts (metadata.yaml) show whether the recorder kept every
message; a lean recorder that dropped some would not count as faster.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from improper_ros.experiments.benchmarks.results_file import write_results
from improper_ros.experiments.demos.bench_targets import THROUGHPUT_SPEEDUP
from improper_ros.experiments.demos.queue_demo import DEMO_TOPICS, start_queue_graph
from improper_ros.experiments.demos.ros_processes import NodeProcess, stop_all

REPO_ROOT = Path(__file__).resolve().parents[3]
BASELINE_REF = "b835100"  # main before issue 12 (lean simulators and recorder)
DOMAIN_BASE = 226  # 226-227: one domain per variant
LOG_FORMAT = "[{severity}] [{time}] [{name}]: {message}"  # the stamps parsed below
STAMP = r"\[(\d+\.\d+)\] \[queue_sim\]: "
PER_SLOT_TOPICS = [t for t in DEMO_TOPICS if t != "/diagnostics"]  # one message per slot each


def baseline_tree(ref: str, into: Path) -> Path:
    """The package (improper_ros/, config/) at git commit `ref`, unpacked under `into`."""
    archive = subprocess.run(["git", "-C", str(REPO_ROOT), "archive", ref, "improper_ros", "config"],
                             capture_output=True, check=False)
    if archive.returncode != 0:
        raise SystemExit(f"cannot read the baseline {ref!r} from {REPO_ROOT}: {archive.stderr.decode().strip()}")
    into.mkdir(parents=True, exist_ok=True)
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive.stdout, check=True)
    return into


def machine_busy_seconds() -> float:
    """CPU seconds every core of the machine spent not idle (other users' load included)."""
    values = [int(v) for v in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    idle = values[3] + values[4]  # idle, iowait
    return (sum(values[:8]) - idle) / os.sysconf("SC_CLK_TCK")


def _stamp(log: Path, event: str) -> float | None:
    match = re.search(STAMP + re.escape(event), log.read_text()) if log.exists() else None
    return float(match.group(1)) if match else None


def run_round(tree: Path, slots: int, domain_id: int, work: Path, timeout: float) -> dict[str, Any]:
    """One demo graph from code tree `tree` for `slots` slots -> slots/s, CPU us/slot per process."""
    # the children (python -m, environment from os.environ) import this tree: -m puts the working
    # directory first on sys.path, PYTHONPATH comes next
    os.chdir(tree)
    os.environ["PYTHONPATH"] = str(tree)
    os.environ["RCUTILS_CONSOLE_OUTPUT_FORMAT"] = LOG_FORMAT
    logs = work / "logs"
    logs.mkdir(parents=True)
    processes: list[NodeProcess] = []
    try:
        sim = start_queue_graph(processes, slots, work / "bag", logs, domain_id,
                                params_file=tree / "config" / "queue_demo.yaml")
        deadline = time.monotonic() + timeout
        while _stamp(sim.log_path, "starting") is None:
            if not sim.alive() or time.monotonic() > deadline:
                raise RuntimeError(f"queue_sim did not start; see {sim.log_path}")
            time.sleep(0.01)
        start = {p.name: p.cpu_seconds() or 0.0 for p in processes}
        busy_start = machine_busy_seconds()
        sim_cpu = start["queue_sim"]
        while sim.alive():  # the simulator exits after its last slot: keep its last reading
            sim_cpu = sim.cpu_seconds() or sim_cpu
            if time.monotonic() > deadline:
                raise RuntimeError(f"queue_sim did not finish {slots} slots in {timeout:.0f} s")
            time.sleep(0.02)
        end = {p.name: p.cpu_seconds() for p in processes if p is not sim}
        busy = machine_busy_seconds() - busy_start
        if sim.process.returncode != 0:
            raise RuntimeError(f"queue_sim exited with {sim.process.returncode}; see {sim.log_path}")
        time.sleep(1.0)  # the last messages reach the recorder
    finally:
        stop_all(processes)
    seconds = _stamp(sim.log_path, f"finished {slots} slots") - _stamp(sim.log_path, "starting")
    end["queue_sim"] = sim_cpu
    cpu = {name: (end[name] - start[name]) / slots * 1e6 for name in start if end.get(name) is not None}
    return {"slots": slots, "seconds": seconds, "cpu_us_per_slot": cpu, "machine_busy_us_per_slot":
            busy / slots * 1e6, "recorded": recorded_counts(work / "bag")}


def recorded_counts(bag: Path) -> dict[str, int]:
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}


def summarise(rounds: list[dict[str, Any]]) -> dict[str, Any]:
    slots = sum(r["slots"] for r in rounds)
    names = rounds[0]["cpu_us_per_slot"]
    cpu = {n: sum(r["cpu_us_per_slot"][n] * r["slots"] for r in rounds) / slots for n in names}
    # every per-slot topic holds one message per slot (the last slot's state is never published)
    complete = all(r["recorded"].get(t, 0) >= r["slots"] - 1 for r in rounds for t in PER_SLOT_TOPICS)
    return {
        "slots_per_second": slots / sum(r["seconds"] for r in rounds),
        "cpu_us_per_slot": cpu,
        "cpu_us_per_slot_total": sum(cpu.values()),
        "machine_busy_us_per_slot": sum(r["machine_busy_us_per_slot"] * r["slots"] for r in rounds) / slots,
        "recorder_complete": complete,
        "rounds": rounds,
    }


@contextlib.contextmanager
def baseline_beside_this_tree(baseline: str | None, prefix: str) -> Iterator[tuple[Path, dict[str, Path]]]:
    """A fresh work folder and the trees to run, "before" (the `baseline` commit; None: none) then "after"
    (this checkout). The rounds point PYTHONPATH and the working folder at a tree; both are put back after."""
    work = Path(tempfile.mkdtemp(prefix=prefix))
    trees = {"after": REPO_ROOT}
    if baseline:
        trees = {"before": baseline_tree(baseline, work / "before_tree"), **trees}
    saved, cwd = os.environ.get("PYTHONPATH"), Path.cwd()
    try:
        yield work, trees
    finally:
        os.chdir(cwd)
        os.environ.pop("PYTHONPATH", None)
        if saved is not None:
            os.environ["PYTHONPATH"] = saved


def run_throughput(slots: int, rounds: int, baseline: str | None, timeout: float) -> dict[str, Any]:
    with baseline_beside_this_tree(baseline, "improper_ros_throughput_") as (work, trees):
        samples: dict[str, list[dict[str, Any]]] = {label: [] for label in trees}
        for turn in range(rounds):
            for i, (label, tree) in enumerate(trees.items()):
                result = run_round(tree, slots, DOMAIN_BASE + i, work / f"{label}_{turn}", timeout)
                print(f"round {turn + 1}/{rounds} {label}: {slots / result['seconds']:.0f} slots/s", flush=True)
                samples[label].append(result)
    results: dict[str, Any] = {label: summarise(got) for label, got in samples.items()}
    if "before" in results:
        results["speedup"] = results["after"]["slots_per_second"] / results["before"]["slots_per_second"]
    results["settings"] = {"slots": slots, "rounds": rounds, "baseline": baseline or None, "cpus": os.cpu_count()}
    return results


def print_table(results: dict[str, Any]) -> None:
    labels = [k for k in ("before", "after") if k in results]
    names = list(results[labels[-1]]["cpu_us_per_slot"])
    print(f"{'CPU us per slot':18}" + "".join(f"{label:>10}" for label in labels))
    for name in [*names, "total"]:
        key = "cpu_us_per_slot_total" if name == "total" else None
        row = [results[lb][key] if key else results[lb]["cpu_us_per_slot"][name] for lb in labels]
        print(f"{name:18}" + "".join(f"{v:10.0f}" for v in row))
    print(f"{'machine busy':18}" + "".join(f"{results[lb]['machine_busy_us_per_slot']:10.0f}" for lb in labels))
    print(f"{'slots/s':18}" + "".join(f"{results[lb]['slots_per_second']:10.0f}" for lb in labels))
    print(f"{'bag complete':18}" + "".join(f"{str(results[lb]['recorder_complete']):>10}" for lb in labels))
    if "speedup" in results:
        met = "met" if results["speedup"] >= THROUGHPUT_SPEEDUP else "NOT met"
        print(f"after/before: {results['speedup']:.2f}x slots/s ({met}: target >= {THROUGHPUT_SPEEDUP:g}x)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--slots", type=int, default=10_000, help="slots per round and variant")
    parser.add_argument("--rounds", type=int, default=2, help="interleaved rounds per variant")
    parser.add_argument("--baseline", default=BASELINE_REF,
                        help=f"git commit measured as 'before' (default {BASELINE_REF}); '' measures this tree only")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds allowed per round")
    parser.add_argument("--json", type=Path, default=None, help="write the results here")


def main_from_args(args: argparse.Namespace) -> int:
    results = run_throughput(args.slots, args.rounds, args.baseline, args.timeout)
    print_table(results)
    write_results(args.json, results, announce=True)
    return 0
