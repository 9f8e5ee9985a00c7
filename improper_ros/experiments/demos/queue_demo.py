"""The queue demo: queue_sim, two queue_controllers, the mixer and a recorder as
separate ROS processes on a private domain, then a report from the bag.

runs/<timestamp>/ gets bag/, report.md, summary.json, probabilities.png,
backlog.png and logs/; runs/latest points at the newest run.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

from tqdm import tqdm

from improper_ros.experiments.demos.ros_processes import NodeProcess, package_config, parameter_args, stop_all

DEMO_TOPICS = [
    "/state", "/reward", "/command", "/mixer/probabilities", "/mixer/selected", "/mixer/learning",
    "/controllers/serve0/command", "/controllers/serve1/command", "/diagnostics",
]

# the mixer's outputs the report is made of
RECORDED_OUTPUTS = ("/mixer/probabilities", "/mixer/selected", "/mixer/learning", "/command")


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
                      graph_ready: Callable[[], None] | None = None) -> NodeProcess:
    """Recorder, serve0, serve1 and the mixer, then queue_sim (returned) once they are up; each
    started process is appended to `processes` at once, so the caller can stop them on any failure.
    mixer_parameters / sim_parameters: -p name:=value on top of the params file. graph_ready: called
    before queue_sim starts, to wait until the graph shows what must be matched."""
    params = ["--params-file", str(params_file or package_config("queue_demo.yaml"))]
    processes.append(NodeProcess("recorder_node", [
        "-p", f"topics:=[{', '.join(DEMO_TOPICS)}]", "-p", f"output:={bag}",
        "-p", f"storage:={storage}"], domain_id, logs / "recorder.log", "recorder"))
    for name in ("serve0", "serve1"):
        processes.append(NodeProcess("queue_controller_node", [*params, "-r", f"__node:={name}"],
                                     domain_id, logs / f"{name}.log", name))
    processes.append(NodeProcess("mixer_node", [*params, "-p", f"seed:={seed}", *parameter_args(mixer_parameters)],
                                 domain_id, logs / "mixer.log", "mixer"))
    time.sleep(2.0)  # let the recorder discover every topic before the first state
    if graph_ready is not None:
        graph_ready()
    # the recorder hears `state` too: wait for all four listeners, or slot 0 can reach the
    # recorder but not a controller and the loop stalls for a resend_period (seen in CI)
    sim = NodeProcess("queue_sim_node", [*params, "-p", f"max_steps:={steps}", "-p", f"seed:={seed}",
                                         "-p", "min_subscribers:=4", *parameter_args(sim_parameters)],
                      domain_id, logs / "queue_sim.log", "queue_sim")
    processes.append(sim)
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
    counter = TickCounter(domain_id)
    try:
        sim = start_queue_graph(processes, steps, run / "bag", logs, domain_id, seed, storage,
                                mixer_parameters=mixer_parameters, sim_parameters=sim_parameters,
                                graph_ready=lambda: counter.wait_for_recorded_outputs(RECORDED_OUTPUTS))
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


class TickCounter:
    """The mixer's tick count from its 1 Hz /diagnostics, for the progress bar.

    Not from mixer/selected: one message per slot through an executor in this
    process took CPU from the graph it reports on (2 cores for five nodes).
    """

    def __init__(self, domain_id: int) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from improper_ros.nodes.mixer_diagnostics import STATUS_NAME

        self.count = 0
        self._status_name = STATUS_NAME
        self._context = rclpy.Context()
        # no rclpy signal handlers here: Ctrl-C must reach the demo as KeyboardInterrupt so that it
        # stops every node it started (rclpy's handler would only shut this context down)
        rclpy.init(context=self._context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self._node = rclpy.create_node("demo_progress", context=self._context)
        self._node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def wait_for_recorded_outputs(self, topics: Sequence[str], timeout: float = 20.0) -> None:
        """Until each topic has a publisher and a subscriber (the mixer and the recorder) in this
        node's view of the graph: on a loaded machine discovery can outlast the fixed wait, and what
        the mixer publishes before the recorder matches is not in the bag. After `timeout` the demo
        goes on (the report says what the bag holds)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if all(self._node.count_publishers(t) and self._node.count_subscribers(t) for t in topics):
                return
            time.sleep(0.1)

    def _on_diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            if status.name == self._status_name:
                ticks = next((v.value for v in status.values if v.key == "ticks"), "")
                with contextlib.suppress(ValueError):  # "123" or, once learning, "123.0"
                    self.count = max(self.count, int(float(ticks)))

    def _spin(self) -> None:
        with contextlib.suppress(Exception):
            self._executor.spin()

    def close(self) -> None:
        self._executor.shutdown()
        self._node.destroy_node()
        self._context.try_shutdown()
        self._thread.join(timeout=2.0)
