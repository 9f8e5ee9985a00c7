"""Where rclpy's private API cannot be trusted, nodes spin on the plain SingleThreadedExecutor and still work.

rclpy_private.lean_loop_unavailable() gives the reason (an unchecked rclpy
version, a missing internal, or IMPROPER_ROS_EXECUTOR=plain); node_main then
logs it and skips the lean loop. The DDS test forces the fallback in every
node of a queue graph (queue_sim, two controllers, the mixer) and checks
that the slots finish and that the nodes really ran on the fallback.
"""

from __future__ import annotations

import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from improper_ros.experiments.demos.ros_processes import NodeProcess, package_config, stop_all
from improper_ros.nodes import rclpy_private

pytestmark = pytest.mark.ros

SLOTS = 300
FALLBACK_LINE = "plain SingleThreadedExecutor, lean loop off"


@pytest.fixture(autouse=True)
def fresh_check(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.delenv(rclpy_private.FORCE_PLAIN, raising=False)
    rclpy_private._api_problem.cache_clear()
    yield
    rclpy_private._api_problem.cache_clear()


def test_the_pinned_rclpy_passes_the_check() -> None:
    assert rclpy_private.rclpy_version() is not None
    assert rclpy_private.lean_loop_unavailable() is None


@pytest.mark.parametrize(("version", "expected"), [("9.0.1", "9.0.1 is not a checked version"),
                                                   ("7.10.0", "7.10.0 is not a checked version"),
                                                   (None, "version unknown")])
def test_an_unchecked_version_turns_the_lean_loop_off(monkeypatch: pytest.MonkeyPatch, version: str | None,
                                                      expected: str) -> None:
    monkeypatch.setattr(rclpy_private, "rclpy_version", lambda: version)
    assert expected in (rclpy_private.lean_loop_unavailable() or "")


def test_a_missing_internal_turns_the_lean_loop_off(monkeypatch: pytest.MonkeyPatch) -> None:
    without_wait_set = SimpleNamespace(Subscription=SimpleNamespace(take_message=object()))
    monkeypatch.setattr(rclpy_private, "_rclpy", without_wait_set)
    assert "lacks WaitSet.get_ready_entities" in (rclpy_private.lean_loop_unavailable() or "")


def test_the_environment_forces_the_fallback(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(rclpy_private.FORCE_PLAIN, "plain")
    assert rclpy_private.lean_loop_unavailable() == "IMPROPER_ROS_EXECUTOR=plain"


def test_queue_graph_runs_over_dds_on_the_fallback(tmp_path: Path, ros_domain_id: int,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """Measured: the whole test, start-up included, in about 3.5 s (machine under load); the bound is 60 s."""
    monkeypatch.setenv(rclpy_private.FORCE_PLAIN, "plain")  # inherited by every node process
    params = ["--params-file", str(package_config("queue_demo.yaml"))]
    processes = [
        NodeProcess("queue_controller_node", [*params, "-r", f"__node:={name}"], ros_domain_id,
                    tmp_path / f"{name}.log", name)
        for name in ("serve0", "serve1")
    ]
    processes.append(NodeProcess("mixer_node", params, ros_domain_id, tmp_path / "mixer.log", "mixer"))
    sim = NodeProcess("queue_sim_node", [*params, "-p", f"max_steps:={SLOTS}"], ros_domain_id,
                      tmp_path / "queue_sim.log", "queue_sim")
    processes.append(sim)
    try:
        deadline = time.monotonic() + 60.0
        while sim.alive() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not sim.alive(), "queue_sim did not finish its slots on the plain executor"
        assert sim.process.returncode == 0
    finally:
        stop_all(processes)
    assert f"finished {SLOTS} slots" in (tmp_path / "queue_sim.log").read_text()
    for name in ("serve0", "serve1", "mixer"):
        assert FALLBACK_LINE in (tmp_path / f"{name}.log").read_text(), f"{name} did not take the fallback"
