"""The queue demo's graph split over three hosts (network namespaces) with real DDS discovery between them.

Host A runs queue_sim and a recorder, host B the two queue controllers (serve0, serve1), host C the
mixer; they share only a bridge on a private subnet (multi_host_network). Every node discovers the
others with ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET over multicast, and Fast DDS is held to UDPv4: its
shared-memory transport would otherwise carry data between namespaces of one machine past the links.

- Negative control: with host B's link down, A and C still talk (the recorder on A hears the mixer's
  /diagnostics from C, and the mixer counts the states it heard from A), but nothing is forwarded.
- With every link up: the slots finish, every command A receives is the answer of the controller the
  mixer selected (serve:i answers i), and the mixture leaves its start pi(serve0) = 0.8 for p* = 0.5.
- With multicast blocked at the bridge, the hosts do not find each other, until a Fast DDS discovery
  server on host C (ROS_DISCOVERY_SERVER, the README's option for such networks) joins them.

Without root, `ip netns` or the wheels' `fastdds`, these tests fail under CI=true and skip elsewhere.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from multi_host_network import bridged_hosts, namespaces_unavailable
from requirements import unavailable

from improper_ros.bag.reader import read_messages
from improper_ros.experiments.demos.ros_processes import NodeProcess, package_config, stop_all

pytestmark = pytest.mark.ros

SLOTS = 3000
P_STAR = 0.5  # best fixed mixture of serve0/serve1 at rates (0.4, 0.4)
START = 0.8  # queue_demo.yaml's theta_init
RECORDED = ["/state", "/command", "/mixer/selected", "/mixer/probabilities", "/controllers/serve0/command",
            "/controllers/serve1/command", "/diagnostics"]
NEGATIVE_WINDOW = 4.0  # seconds the graph runs, once it is up, with host B unreachable
START_TIMEOUT = 60.0  # seconds for the processes to start and discover each other on a loaded machine


@pytest.fixture(scope="module")
def hosts():
    reason = namespaces_unavailable()
    if reason is not None:
        unavailable(f"multi-host test needs network namespaces: {reason}")
    with bridged_hosts(["a", "b", "c"]) as net:
        yield net


@pytest.fixture
def across_hosts(monkeypatch: pytest.MonkeyPatch, ros_domain_id: int) -> int:
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    monkeypatch.setenv("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    return ros_domain_id


def start_graph(net, domain: int, logs: Path, sim_args: list[str]) -> tuple[list[NodeProcess], NodeProcess]:
    params = ["--params-file", str(package_config("queue_demo.yaml"))]
    processes = [NodeProcess("recorder_node", ["-p", f"topics:=[{', '.join(RECORDED)}]", "-p",
                                               f"output:={logs / 'bag'}"],
                             domain, logs / "recorder.log", "recorder", net.launcher("a"))]
    for name in ("serve0", "serve1"):
        processes.append(NodeProcess("queue_controller_node", [*params, "-r", f"__node:={name}"], domain,
                                     logs / f"{name}.log", name, net.launcher("b")))
    processes.append(NodeProcess("mixer_node", params, domain, logs / "mixer.log", "mixer", net.launcher("c")))
    time.sleep(2.0)  # the recorder subscribes once it has seen each topic's publisher
    sim = NodeProcess("queue_sim_node", [*params, *sim_args], domain, logs / "queue_sim.log", "queue_sim",
                      net.launcher("a"))
    return [*processes, sim], sim


def wait_for_log(log: Path, text: str, seconds: float = START_TIMEOUT) -> None:
    deadline = time.monotonic() + seconds
    while not (log.exists() and text in log.read_text()):
        assert time.monotonic() < deadline, f"{log.name} did not say {text!r} within {seconds:.0f} s"
        time.sleep(0.1)


def recorded(bag: Path) -> dict[str, list]:
    messages: dict[str, list] = {topic: [] for topic in RECORDED}
    for message in read_messages(bag, RECORDED):
        messages[message.topic].append(message.message)
    return messages


def mixer_values(diagnostics: list) -> list[dict[str, str]]:
    return [{kv.key: kv.value for kv in status.values}
            for array in diagnostics for status in array.status if status.name == "improper_ros: mixer"]


def test_nothing_is_forwarded_while_the_controllers_host_is_unreachable(hosts, across_hosts: int,
                                                                        tmp_path: Path) -> None:
    hosts.set_link("b", up=False)
    try:
        # 2 state subscribers (the mixer and the recorder): with B unreachable the controllers never count
        processes, sim = start_graph(hosts, across_hosts, tmp_path, ["-p", "min_subscribers:=2",
                                                                      "-p", "resend_period:=1.0"])
        try:
            wait_for_log(sim.log_path, "starting")  # it heard the mixer on C and the recorder
            time.sleep(NEGATIVE_WINDOW)
            assert sim.alive(), "queue_sim stopped although it cannot have had a single command"
        finally:
            stop_all(processes)
    finally:
        hosts.set_link("b", up=True)
    got = recorded(tmp_path / "bag")
    assert len(got["/state"]) >= 2, "queue_sim on A never started (it needs the mixer on C)"
    from_mixer = mixer_values(got["/diagnostics"])
    assert from_mixer, "no /diagnostics from the mixer on C reached A: the A-C link is not working"
    assert max(int(v["silent_ticks"]) for v in from_mixer) >= 1, "the mixer on C never heard a state from A"
    assert max(int(v["forwarded"]) for v in from_mixer) == 0, "the mixer counted a forwarded command"
    assert got["/controllers/serve0/command"] == got["/controllers/serve1/command"] == []
    assert got["/command"] == [], "a command was forwarded although no controller was reachable"


def test_slots_finish_and_the_mixture_moves_toward_p_star_across_hosts(hosts, across_hosts: int,
                                                                       tmp_path: Path) -> None:
    """Measured (loaded 2-core VM): 3000 slots in 4.4 s once discovered, the whole test in about 10 s.

    The lock-step run is deterministic given its seeds and matched the single-host demo exactly:
    pi(serve0) first within 0.05 of p* at slot 500, closest 0.011; mean |pi - p*| over slots
    1500-3000 is 0.104 against the bound of 0.15 (half the start's distance).
    """
    processes, sim = start_graph(hosts, across_hosts, tmp_path, ["-p", f"max_steps:={SLOTS}",
                                                                  "-p", "min_subscribers:=4"])
    try:
        wait_for_slots(sim, START_TIMEOUT)
        assert not sim.alive(), f"queue_sim did not finish {SLOTS} slots within {START_TIMEOUT:.0f} s"
        assert sim.process.returncode == 0
        time.sleep(1.0)  # the last messages reach the recorder
    finally:
        stop_all(processes)
    assert f"finished {SLOTS} slots" in (tmp_path / "queue_sim.log").read_text()
    got = recorded(tmp_path / "bag")
    commands = [m.data for m in got["/command"]]
    selected = [m.data for m in got["/mixer/selected"]]
    assert len(commands) == len(selected) == SLOTS
    # serve:i always answers i: each command A received is the answer of the controller the mixer chose
    assert commands == selected
    assert set(commands) == {0, 1}
    assert len(got["/controllers/serve0/command"]) >= SLOTS and len(got["/controllers/serve1/command"]) >= SLOTS

    pi = np.array([m.data[0] for m in got["/mixer/probabilities"]])
    assert abs(pi[0] - START) < 0.02, f"pi(serve0) started at {pi[0]:.3f}, not at theta_init's {START}"
    distance = np.abs(pi - P_STAR)
    assert distance.min() < 0.05, f"pi(serve0) never came within 0.05 of p* (closest {distance.min():.3f})"
    second_half = distance[SLOTS // 2:].mean()
    assert second_half < 0.5 * abs(START - P_STAR), f"mean |pi - p*| over the second half: {second_half:.3f}"


def discovery_server_command() -> list[str] | None:
    """`fastdds discovery` as the ros-jazzy wheels install it (None if they do not)."""
    tool = Path(sys.prefix) / "bin" / "fastdds"
    return [str(tool), "discovery"] if tool.exists() else None


def stop_session(process: subprocess.Popen) -> None:
    """SIGTERM to the process's whole session (it leads it), SIGKILL to whatever is left after 5 s."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGTERM)
    with contextlib.suppress(subprocess.TimeoutExpired):
        process.wait(timeout=5)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGKILL)
    process.wait()


def wait_for_slots(sim: NodeProcess, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while sim.alive() and time.monotonic() < deadline:
        time.sleep(0.2)


def test_without_multicast_a_discovery_server_joins_the_hosts(hosts, across_hosts: int, tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """Measured (loaded 2-core VM): with the server, queue_sim found its 3 listeners 0.8 s after it started
    and ran 1000 slots in 1.4 s; without it, none in 5 s. The whole test takes about 12 s."""
    server = discovery_server_command()
    if server is None:
        unavailable("the Fast DDS discovery server tool (fastdds) is not installed")
    params = ["--params-file", str(package_config("queue_demo.yaml"))]

    def graph(logs: Path) -> tuple[list[NodeProcess], NodeProcess]:
        logs.mkdir()
        processes = [NodeProcess("queue_controller_node", [*params, "-r", f"__node:={name}"], across_hosts,
                                 logs / f"{name}.log", name, hosts.launcher("b")) for name in ("serve0", "serve1")]
        processes.append(NodeProcess("mixer_node", params, across_hosts, logs / "mixer.log", "mixer",
                                     hosts.launcher("c")))
        sim = NodeProcess("queue_sim_node", [*params, "-p", "max_steps:=1000"], across_hosts, logs / "queue_sim.log",
                          "queue_sim", hosts.launcher("a"))
        return [*processes, sim], sim

    for host in hosts.hosts:
        hosts.set_multicast(host, on=False)
    try:
        processes, sim = graph(tmp_path / "multicast_off")
        try:
            wait_for_log(tmp_path / "multicast_off" / "mixer.log", "mixing")  # every node is up by now
            wait_for_slots(sim, 5.0)
            assert sim.alive(), "queue_sim finished although no host could discover another"
        finally:
            stop_all(processes)
        assert "starting" not in (tmp_path / "multicast_off" / "queue_sim.log").read_text()

        address = f"{hosts.address['c']}:11811"
        libs = [Path(sys.prefix) / "lib", *Path(sys.prefix).glob("lib/python3*/site-packages/ros_fastrtps.libs")]
        tool_env = {**os.environ, "LD_LIBRARY_PATH": os.pathsep.join(map(str, libs))}
        with open(tmp_path / "discovery_server.log", "w") as log:
            # a session of its own: `fastdds` runs the server as a grandchild, which must be stopped too
            discovery = subprocess.Popen([*hosts.launcher("c"), *server, "--server-id", "0", "-l", hosts.address["c"],
                                          "-p", "11811"], env=tool_env, stdout=log, stderr=subprocess.STDOUT,
                                         start_new_session=True)
        try:
            monkeypatch.setenv("ROS_DISCOVERY_SERVER", address)
            processes, sim = graph(tmp_path / "discovery_server")
            try:
                wait_for_slots(sim, START_TIMEOUT)
                assert not sim.alive(), "queue_sim did not finish its slots through the discovery server"
            finally:
                stop_all(processes)
        finally:
            stop_session(discovery)
    finally:
        for host in hosts.hosts:
            hosts.set_multicast(host, on=True)
    assert sim.process.returncode == 0
    assert "finished 1000 slots" in (tmp_path / "discovery_server" / "queue_sim.log").read_text()
    assert "Server is running" in (tmp_path / "discovery_server.log").read_text()
