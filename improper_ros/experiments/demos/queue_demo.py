"""The queue demo: queue_sim, two queue_controllers, the mixer and a recorder as
separate ROS processes on a private domain, then a report from the bag.

runs/<timestamp>/ gets bag/, report.md, summary.json, probabilities.png,
backlog.png and logs/; runs/latest points at the newest run.
"""

from __future__ import annotations

import threading
import time
from datetime import datetime
from pathlib import Path
from typing import Any

from tqdm import tqdm

from improper_ros.experiments.demos.ros_processes import NodeProcess, package_config, stop_all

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
    params = ["--params-file", str(package_config("queue_demo.yaml"))]
    processes: list[NodeProcess] = []
    counter = TickCounter(domain_id)
    try:
        processes.append(NodeProcess("recorder_node", [
            "-p", f"topics:=[{', '.join(DEMO_TOPICS)}]", "-p", f"output:={run / 'bag'}",
            "-p", f"storage:={storage}"], domain_id, logs / "recorder.log", "recorder"))
        for name in ("serve0", "serve1"):
            processes.append(NodeProcess("queue_controller_node", [*params, "-r", f"__node:={name}"],
                                         domain_id, logs / f"{name}.log", name))
        processes.append(NodeProcess("mixer_node", [*params, "-p", f"seed:={seed}", *_overrides(mixer_parameters)],
                                     domain_id, logs / "mixer.log", "mixer"))
        time.sleep(2.0)  # let the recorder discover every topic before the first state
        # the recorder hears `state` too: wait for all four listeners, or slot 0 can reach the
        # recorder but not a controller and the loop stalls for a resend_period (seen in CI)
        sim = NodeProcess("queue_sim_node", [*params, "-p", f"max_steps:={steps}", "-p", f"seed:={seed}",
                                             "-p", "min_subscribers:=4", *_overrides(sim_parameters)],
                          domain_id, logs / "queue_sim.log", "queue_sim")
        processes.append(sim)
        started = time.monotonic()
        with tqdm(total=steps, desc="queue demo", unit="step", mininterval=1.0) as bar:
            while sim.alive():
                time.sleep(0.5)
                bar.update(max(0, min(counter.count, steps) - bar.n))
                if timeout is not None and time.monotonic() - started > timeout:
                    raise TimeoutError(f"the demo did not finish {steps} steps in {timeout:.0f} s")
            bar.update(steps - bar.n)
        if sim.process.returncode != 0:
            raise RuntimeError(f"queue_sim exited with {sim.process.returncode}; see {logs / 'queue_sim.log'}")
        time.sleep(1.0)  # the last messages reach the recorder
    finally:
        counter.close()
        stop_all(processes)
    summary = write_report(run / "bag", run)
    summary["run_dir"] = str(run)
    return summary


def _overrides(parameters: dict[str, str] | None) -> list[str]:
    return [a for name, value in (parameters or {}).items() for a in ("-p", f"{name}:={value}")]


class TickCounter:
    """Counts mixer/selected messages on the demo's domain, for the progress bar."""

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        from std_msgs.msg import Int32

        self.count = 0
        self._context = rclpy.Context()
        # no rclpy signal handlers here: Ctrl-C must reach the demo as KeyboardInterrupt so that it
        # stops every node it started (rclpy's handler would only shut this context down)
        rclpy.init(context=self._context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self._node = rclpy.create_node("demo_progress", context=self._context)
        self._node.create_subscription(Int32, "/mixer/selected", self._on_selected, 100)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _on_selected(self, msg: Any) -> None:
        self.count += 1

    def _spin(self) -> None:
        import contextlib

        with contextlib.suppress(Exception):
            self._executor.spin()

    def close(self) -> None:
        self._executor.shutdown()
        self._node.destroy_node()
        self._context.try_shutdown()
        self._thread.join(timeout=2.0)
