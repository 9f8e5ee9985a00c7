"""Where the robot graph's time goes: CPU, wake-ups and callbacks per process, messages per topic, per sim second.

The graph is the robot demo's (experiments/demos/robot_demo.start_robot_graph: recorder, three
path_followers, the mixer learning on its 20 Hz sim-time timer, diffdrive_sim at real_time_factor),
run from a code tree the node processes import (PYTHONPATH, as bench/demo_throughput.py does):
"after" is this checkout, "before" a baseline commit's `git archive`, in interleaved rounds.

Per process, over the window from the simulator's first status at or past `warmup` sim seconds
to its finished status (the simulator's own sim seconds, from /diagnostics):

- CPU seconds per sim second: user + system of every thread (DDS's included, /proc/<pid>/stat).
  The graph can run at 5x real time on 2 cores only if their sum stays well below 2 / 5 = 0.4.
  This is what a loaded machine does not change much, unlike sim seconds per wall second;
- wake-ups per sim second: context switches of all its threads (/proc/<pid>/task/*/status);
- callbacks per sim second, per entity (callback_census.py, counted over the whole run, start-up
  included, divided by the run's sim seconds);
- RSS at the end.

Per topic: messages per sim second (the bag's counts; /clock the simulator's own count).
Wall-clock rates are given too, but on a shared machine they measure the machine.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path
from typing import Any

from improper_ros.experiments.demos.graph_monitor import GraphMonitor
from improper_ros.experiments.demos.robot_demo import start_robot_graph
from improper_ros.experiments.demos.ros_processes import NodeProcess, stop_all
from improper_ros.experiments.robot import callback_census

SAMPLE_PERIOD = 0.01  # s between looks for a new simulator status


def thread_switches(pid: int) -> int | None:
    """Voluntary + involuntary context switches of every thread of `pid` (None once it is gone)."""
    total = 0
    try:
        for task in Path(f"/proc/{pid}/task").iterdir():
            for line in (task / "status").read_text().splitlines():
                if line.startswith(("voluntary_ctxt_switches", "nonvoluntary_ctxt_switches")):
                    total += int(line.split()[1])
    except OSError:
        return None
    return total


def thread_cpu(pid: int) -> dict[str, float] | None:
    """CPU seconds of `pid`'s threads by kind: its main thread (the node's Python loop), Fast DDS's
    (named dds.*) and its other threads (the executor's, when the lean loop runs beside it)."""
    kinds = {"main": 0.0, "dds": 0.0, "other": 0.0}
    try:
        for task in Path(f"/proc/{pid}/task").iterdir():
            fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
            seconds = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
            name = (task / "comm").read_text().strip()
            kind = "main" if task.name == str(pid) else "dds" if name.startswith("dds.") else "other"
            kinds[kind] += seconds
    except OSError:
        return None
    return kinds


def rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def machine_busy_seconds() -> float:
    """CPU seconds every core spent not idle (other users' load included)."""
    values = [int(v) for v in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    return (sum(values[:8]) - values[3] - values[4]) / os.sysconf("SC_CLK_TCK")


def _sample(processes: list[NodeProcess], sim_seconds: float) -> dict[str, Any]:
    return {"sim": sim_seconds, "wall": time.monotonic(), "machine": machine_busy_seconds(),
            "processes": {p.name: {"cpu": p.cpu_seconds(), "switches": thread_switches(p.process.pid),
                                   "threads": thread_cpu(p.process.pid), "rss_mb": rss_mb(p.process.pid)}
                          for p in processes}}


def _census(folder: Path, processes: list[NodeProcess]) -> dict[str, dict[str, int]]:
    """Callback counts per process name, from the files the processes wrote at exit."""
    names = {p.process.pid: p.name for p in processes}
    found: dict[str, dict[str, int]] = {}
    for file in folder.glob("*.json"):
        name = names.get(int(file.stem))
        if name is None:
            continue
        for counts in json.loads(file.read_text()).values():
            for label, count in counts.items():
                found.setdefault(name, {})[label] = found.get(name, {}).get(label, 0) + count
    return found


def profile_run(tree: Path, sim_seconds: float, real_time_factor: float, domain_id: int, work: Path,
                warmup: float = 5.0) -> dict[str, Any]:
    """One run of the graph from code tree `tree` (its improper_ros/ and config/)."""
    from improper_ros.evaluate.recording_check import recording_check

    census_dir, counts_dir, logs = work / "census", work / "callbacks", work / "logs"
    for folder in (census_dir, logs):
        folder.mkdir(parents=True)
    shutil.copy(callback_census.__file__, census_dir / "sitecustomize.py")
    # the children (python -m, environment from os.environ) import `tree`: -m puts the working
    # directory first on sys.path, then PYTHONPATH (the census first)
    os.chdir(tree)
    os.environ["PYTHONPATH"] = os.pathsep.join([str(census_dir), str(tree)])
    os.environ[callback_census.FOLDER] = str(counts_dir)
    processes: list[NodeProcess] = []
    monitor = GraphMonitor(domain_id)
    samples: list[dict[str, Any]] = []
    try:
        sim = start_robot_graph(processes, "chicane", sim_seconds, real_time_factor, work / "bag", logs, domain_id,
                                0, monitor, params_file=tree / "config" / "robot_demo.yaml")
        seen, deadline = None, time.monotonic() + 60.0 + 10.0 * sim_seconds
        while time.monotonic() < deadline:
            status = monitor.simulator
            if status is not seen and status is not None and status.get("phase") in ("running", "finished"):
                seen = status
                sim_now = float(status["sim_seconds"])
                if status["phase"] == "finished" or sim_now >= warmup:
                    samples.append(_sample(processes, sim_now))
                if status["phase"] == "finished":
                    break
            if not sim.alive() and seen is not None and seen.get("phase") != "finished":
                raise RuntimeError(f"diffdrive_sim exited with {sim.process.returncode}; see {logs}")
            time.sleep(SAMPLE_PERIOD)
        else:
            raise TimeoutError(f"diffdrive_sim did not finish {sim_seconds} sim s; see {logs}")
        monitor.drain()
    finally:
        monitor.close()
        stop_all(processes)
        os.environ.pop(callback_census.FOLDER, None)
    if len(samples) < 2:
        raise RuntimeError("fewer than two simulator statuses in the window")
    first, last = samples[0], samples[-1]
    sim_window, wall_window = last["sim"] - first["sim"], last["wall"] - first["wall"]
    recording = recording_check(work / "bag")
    run_sim = recording["simulator"]["sim_seconds"] if recording["simulator"] else sim_seconds
    census = _census(counts_dir, processes)
    per_process = {}
    for process in processes:
        start, end = first["processes"][process.name], last["processes"][process.name]
        cpu = None if None in (start["cpu"], end["cpu"]) else end["cpu"] - start["cpu"]
        switches = None if None in (start["switches"], end["switches"]) else end["switches"] - start["switches"]
        callbacks = census.get(process.name, {})
        threads = None if None in (start["threads"], end["threads"]) else {
            kind: (end["threads"][kind] - start["threads"][kind]) / sim_window for kind in end["threads"]}
        per_process[process.name] = {
            "cpu_per_sim_s_by_thread": threads,
            "cpu_per_sim_s": None if cpu is None else cpu / sim_window,
            "cpu_per_wall_s": None if cpu is None else cpu / wall_window,
            "wakeups_per_sim_s": None if switches is None else switches / sim_window,
            "callbacks_per_sim_s": sum(callbacks.values()) / run_sim if callbacks else None,
            "callbacks": {label: count / run_sim for label, count in sorted(callbacks.items(), key=lambda kv: -kv[1])},
            "rss_mb": end["rss_mb"],
        }
    topics = {name: entry["recorded"] / run_sim for name, entry in recording["topics"].items()}
    clock_count = _published(logs / "diffdrive_sim.log", "/clock")
    if clock_count is not None:
        topics["/clock"] = clock_count / run_sim
    cpus = [p["cpu_per_sim_s"] for p in per_process.values() if p["cpu_per_sim_s"] is not None]
    return {
        "window": {"sim_seconds": sim_window, "wall_seconds": wall_window, "from_sim": first["sim"]},
        "sim_per_wall": sim_window / wall_window,
        "machine_cpu_per_wall_s": (last["machine"] - first["machine"]) / wall_window,
        "total_cpu_per_sim_s": sum(cpus),
        "processes": per_process,
        "topics": dict(sorted(topics.items())),
        "recording_complete": recording["complete"],
    }


def _published(log: Path, topic: str) -> int | None:
    """The simulator's own count of `topic` from its final log line ("published /clock 7201, ...")."""
    import re

    text = log.read_text() if log.exists() else ""
    match = re.findall(rf"published .*?{re.escape(topic)} (\d+)", text)
    return int(match[-1]) if match else None


def run_profiles(sim_seconds: float, real_time_factor: float, rounds: int, baseline: str | None,
                 domain_base: int, warmup: float = 5.0) -> dict[str, Any]:
    """Interleaved rounds of "before" (the `baseline` commit; None: none) and "after" (this checkout)."""
    from improper_ros.experiments.demos.demo_throughput import baseline_beside_this_tree

    load_before = os.getloadavg()[0]
    with baseline_beside_this_tree(baseline, "improper_ros_graph_profile_") as (work, trees):
        runs: dict[str, list[dict[str, Any]]] = {label: [] for label in trees}
        for turn in range(rounds):
            for i, (label, tree) in enumerate(trees.items()):
                result = profile_run(tree, sim_seconds, real_time_factor, domain_base + i,
                                     work / f"{label}_{turn}", warmup)
                print(f"round {turn + 1}/{rounds} {label}: {result['total_cpu_per_sim_s']:.3f} CPU s per sim s, "
                      f"{result['sim_per_wall']:.2f} sim s per wall s", flush=True)
                runs[label].append(result)
    return {"sim_seconds": sim_seconds, "real_time_factor": real_time_factor, "rounds": rounds,
            "baseline": baseline or None, "warmup": warmup, "cpus": os.cpu_count(),
            "load_average": [load_before, os.getloadavg()[0]], "runs": runs}
