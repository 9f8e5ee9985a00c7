"""The mixer's /diagnostics tell the truth when the simulator stops.

The queue graph (queue_sim, two queue_controllers, a lock-step mixer) runs as real processes over
DDS. While states flow the status is OK; once queue_sim is stopped, within state_timeout + 2 s the
status is WARN with "no state for N s", every controller whose command is older than its timeout
shows `fresh_<name>: False`, and `ticks` reads as an integer.
Measured: the WARN arrived 1.80 s after queue_sim had exited (two runs; diagnostics come at 1 Hz),
against the bound of state_timeout + 2 s = 3 s.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from requirements import require

require("rclpy")

from dds_observer import MIXER_STATUS, ObserverNode  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402

from improper_ros.experiments.demos.ros_processes import NodeProcess, package_config, stop_all  # noqa: E402

pytestmark = pytest.mark.ros
STATE_TIMEOUT = 1.0


class DiagnosticsObserver(ObserverNode):
    def __init__(self, domain: int) -> None:
        super().__init__("diagnostics_observer", domain)
        self.received: list[tuple[float, DiagnosticStatus]] = []
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self.spin()

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        with self.lock:
            self.received += [(time.monotonic(), s) for s in msg.status if s.name == MIXER_STATUS]

    def first_since(self, since: float, condition, timeout: float) -> tuple[float, DiagnosticStatus] | None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self.lock:
                found = [(t, s) for t, s in self.received if t >= since and condition(s)]
            if found:
                return found[0]
            time.sleep(0.05)
        return None



def _values(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def test_stopped_simulator_makes_the_mixer_warn_no_state(ros_domain_id: int, tmp_path: Path) -> None:
    params = ["--params-file", str(package_config("queue_demo.yaml"))]
    processes = []
    observer = DiagnosticsObserver(ros_domain_id)
    try:
        for name in ("serve0", "serve1"):
            processes.append(NodeProcess("queue_controller_node", [*params, "-r", f"__node:={name}"],
                                         ros_domain_id, tmp_path / f"{name}.log", name))
        processes.append(NodeProcess("mixer_node", [*params, "-p", f"state_timeout:={STATE_TIMEOUT}"],
                                     ros_domain_id, tmp_path / "mixer.log", "mixer"))
        sim = NodeProcess("queue_sim_node", [*params, "-p", "max_steps:=0"], ros_domain_id,
                          tmp_path / "queue_sim.log", "queue_sim")
        processes.append(sim)
        running = observer.first_since(
            0.0, lambda s: s.level == DiagnosticStatus.OK and int(_values(s)["ticks"]) > 100, timeout=60
        )
        assert running is not None, "the running graph never reported OK: " + (tmp_path / "mixer.log").read_text()
        values = _values(running[1])
        assert running[1].message == "all controllers fresh"
        assert values["ticks"].isdigit(), f"ticks reads {values['ticks']!r}"

        sim.stop()
        stopped = time.monotonic()
        warned = observer.first_since(
            stopped, lambda s: s.level == DiagnosticStatus.WARN and "no state for" in s.message,
            timeout=STATE_TIMEOUT + 2.0,
        )
        assert warned is not None, f"no WARN 'no state' within {STATE_TIMEOUT + 2.0} s of stopping the simulator"
        values = _values(warned[1])
        assert float(values["state_age"]) > STATE_TIMEOUT
        for name in ("serve0", "serve1"):
            age, timeout = float(values[f"age_{name}"]), float(values[f"timeout_{name}"])
            assert values[f"fresh_{name}"] == str(age <= timeout), (name, values)
        assert values["ticks"].isdigit()
    finally:
        observer.close()
        stop_all(processes)
