"""The queue demo: queue_sim, two queue_controllers, the mixer and a recorder as
separate ROS processes on a private domain, then a report from the bag.

runs/<timestamp>/ gets bag/, report.md, summary.json, probabilities.png,
backlog.png and logs/; runs/latest points at the newest run.

queue_sim starts paused and runs once the recorder is ready, and the recorder
drains before anything stops (experiments/demos/graph_monitor.py): the bag holds
every slot, and the summary's `recording` says so per topic.
"""

from __future__ import annotations

import time
from datetime import datetime
from pathlib import Path
from typing import Any

from tqdm import tqdm

from improper_ros.experiments.demos.graph_monitor import GraphMonitor, recorder_args
from improper_ros.experiments.demos.ros_processes import NodeProcess, package_config, parameter_args, stop_all

DEMO_TOPICS = [
    "/state", "/reward", "/command", "/mixer/probabilities", "/mixer/selected", "/mixer/learning",
    "/controllers/serve0/command", "/controllers/serve1/command", "/diagnostics",
]


def new_run_dir(root: Path) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    run = root / datetime.now().strftime("%Y%m%d-%H%M%S")
    suffix = 1
    while run.exists():
        run = root / f"{datetime.now():%Y%m%d-%H%M%S}-{suffix}"
        suffix += 1
    run.mkdir()
    latest = root / "latest"
    if latest.is_symlink() or latest.exists():
        latest.unlink()
    latest.symlink_to(run.name)
    return run


def start_queue_graph(processes: list[NodeProcess], steps: int, bag: Path, logs: Path, domain_id: int,
                      seed: int = 0, storage: str = "mcap", params_file: Path | None = None,
                      mixer_parameters: dict[str, str] | None = None,
                      sim_parameters: dict[str, str] | None = None,
                      monitor: GraphMonitor | None = None) -> NodeProcess:
    """Recorder, serve0, serve1, the mixer and queue_sim (returned); each started process is appended
    to `processes` at once, so the caller can stop them on any failure. mixer_parameters /
    sim_parameters: -p name:=value on top of the params file. With `monitor`, queue_sim starts paused
    and runs once the recorder is ready (graph_monitor.py); without (a code tree from before
    `paused`, as bench/demo_throughput.py runs), it starts after a fixed 2 s for discovery."""
    params = ["--params-file", str(params_file or package_config("queue_demo.yaml"))]
    recording = recorder_args(DEMO_TOPICS, bag, storage) if monitor is not None else [
        "-p", f"topics:=[{', '.join(DEMO_TOPICS)}]", "-p", f"output:={bag}", "-p", f"storage:={storage}"]
    processes.append(NodeProcess("recorder_node", recording, domain_id, logs / "recorder.log", "recorder"))
    for name in ("serve0", "serve1"):
        processes.append(NodeProcess("queue_controller_node", [*params, "-r", f"__node:={name}"],
                                     domain_id, logs / f"{name}.log", name))
    processes.append(NodeProcess("mixer_node", [*params, "-p", f"seed:={seed}", *parameter_args(mixer_parameters)],
                                 domain_id, logs / "mixer.log", "mixer"))
    if monitor is None:
        time.sleep(2.0)  # let the recorder discover every topic before the first state
    # the recorder hears `state` too: wait for all four listeners, or slot 0 can reach the
    # recorder but not a controller and the loop stalls for a resend_period (seen in CI)
    paused = ["-p", "paused:=true"] if monitor is not None else []
    sim = NodeProcess("queue_sim_node", [*params, "-p", f"max_steps:={steps}", "-p", f"seed:={seed}",
                                         "-p", "min_subscribers:=4", *paused, *parameter_args(sim_parameters)],
                      domain_id, logs / "queue_sim.log", "queue_sim")
    processes.append(sim)
    if monitor is not None:
        monitor.wait_for_recorder()
        monitor.unpause("/queue_sim")
    return sim


def run_queue_demo(steps: int, root: Path, domain_id: int, seed: int = 0, storage: str = "mcap",
                   timeout: float | None = None, mixer_parameters: dict[str, str] | None = None,
                   sim_parameters: dict[str, str] | None = None) -> dict[str, Any]:
    """Run the graph for `steps` slots; returns the report's summary. mixer_parameters and
    sim_parameters: -p name:=value on top of config/queue_demo.yaml (e.g. {"hold_ticks": "10"})."""
    # The ROS wheels re-exec python on the first rclpy import: do it before any side effect.
    import rclpy  # noqa: F401

    from improper_ros.evaluate.report import write_report

    run = new_run_dir(root)
    logs = run / "logs"
    logs.mkdir()
    processes: list[NodeProcess] = []
    monitor = GraphMonitor(domain_id)
    try:
        sim = start_queue_graph(processes, steps, run / "bag", logs, domain_id, seed, storage,
                                mixer_parameters=mixer_parameters, sim_parameters=sim_parameters, monitor=monitor)
        started = time.monotonic()
        with tqdm(total=steps, desc="queue demo", unit="step", mininterval=1.0) as bar:
            while sim.alive():
                time.sleep(0.5)
                bar.update(max(0, min(monitor.count, steps) - bar.n))
                if timeout is not None and time.monotonic() - started > timeout:
                    raise TimeoutError(f"the demo did not finish {steps} steps in {timeout:.0f} s")
            bar.update(steps - bar.n)
        if sim.process.returncode != 0:
            raise RuntimeError(f"queue_sim exited with {sim.process.returncode}; see {logs / 'queue_sim.log'}")
        monitor.drain()
    finally:
        monitor.close()
        stop_all(processes)
    summary = write_report(run / "bag", run)
    summary["run_dir"] = str(run)
    return summary
