"""The tiny paper pipeline on a Dask scheduler on host A with one worker on each of hosts B and C
(network namespaces on one bridge, multi_host_network); the worker on B is killed (SIGKILL, with its
nanny) midway, while it holds tasks, and the run still finishes, with the summary of a sequential run.

Recovery is read from the scheduler's own records (dask_scheduler_records.py, a client on host A): its
"remove-worker" event names the tasks B was processing when it died, and its task stream shows each of
them finished on C, none on B.

Measured (2 cores, shared): the test took 43 s at a load of 8, 135 s at 14; B was killed once the
client had cached 15 tasks and B held a task: it was processing 2 (the one it ran and the one the
scheduler's default worker-saturation of 1.1 lets a one-thread worker hold), both finished on C, and
B had finished 12 others before.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import dask_scheduler_records
from multi_host_network import bridged_hosts, namespaces_unavailable
from paper_summaries import cached_tasks, without_timings
from requirements import unavailable

PORT = 8786


def _require_namespaces() -> None:
    reason = namespaces_unavailable()
    if reason is not None:
        unavailable(f"multi-host test needs network namespaces: {reason}")


def _start(command: list[str], log: Path) -> subprocess.Popen:
    return subprocess.Popen(command, stdout=log.open("wb"), stderr=subprocess.STDOUT, start_new_session=True)


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGKILL)
    process.wait()


def test_paper_trials_across_three_hosts_survive_a_killed_worker(tmp_path: Path) -> None:
    _require_namespaces()
    sequential = tmp_path / "sequential"
    paper = [sys.executable, "-m", "improper_ros.experiments.cli.paper", "--tiny", "--quiet"]
    subprocess.run([*paper, "--out", str(sequential), "--workers", "0", "--no-cache"], check=True, timeout=300)

    with bridged_hosts(["a", "b", "c"]) as net:
        address = f"tcp://{net.address['a']}:{PORT}"
        processes = {"scheduler": _start([*net.launcher("a"), sys.executable, "-m", "distributed.cli.dask_scheduler",
                                          "--host", net.address["a"], "--port", str(PORT), "--no-dashboard"],
                                         tmp_path / "scheduler.log")}
        records = [*net.launcher("a"), sys.executable, dask_scheduler_records.__file__]
        try:
            subprocess.run([*records, "watch", address], check=True, timeout=60)  # before any task finishes
            for host in ("b", "c"):
                worker = [sys.executable, "-m", "distributed.cli.dask_worker", address, "--host", net.address[host],
                          "--nworkers", "1", "--nthreads", "1", "--no-dashboard", "--name", f"worker-{host}"]
                processes[host] = _start([*net.launcher(host), *worker], tmp_path / f"worker-{host}.log")
            out = tmp_path / "distributed"
            client = _start([*net.launcher("a"), *paper, "--out", str(out), "--scheduler", address],
                            tmp_path / "client.log")
            processes["client"] = client
            deadline = time.monotonic() + 240
            while cached_tasks(out / ".trials") < 15:
                assert client.poll() is None, (tmp_path / "client.log").read_text()[-2000:]
                assert time.monotonic() < deadline, "no 15 tasks finished in 240 s"
                time.sleep(0.05)
            scheduler_log = (tmp_path / "scheduler.log").read_text()
            assert "worker-b" in scheduler_log and "worker-c" in scheduler_log  # both hosts took part
            # B's worker and its nanny, killed while B holds tasks: they are lost with it
            killed = subprocess.run([*records, "kill-when-busy", address, "worker-b", str(processes["b"].pid)],
                                    check=True, timeout=150, capture_output=True, text=True)
            processes["b"].wait(timeout=30)
            assert client.wait(timeout=300) == 0, (tmp_path / "client.log").read_text()[-2000:]
            subprocess.run([*records, "collect", address, str(tmp_path / "records.json")], check=True, timeout=60)
        finally:
            for process in processes.values():
                _stop(process)
    records = json.loads((tmp_path / "records.json").read_text())
    b, c = json.loads(killed.stdout)["address"], records["workers"]["worker-c"]
    removal = [r for r in records["removals"] if r["worker"] == b]
    assert len(removal) == 1 and not removal[0]["expected"]  # B died, it did not retire
    lost = removal[0]["processing"]
    assert lost  # B held tasks when it was killed
    finished_on: dict[str, list[str]] = {}
    for record in records["finished"]:
        finished_on.setdefault(record["key"], []).append(record["worker"])
    assert {key: finished_on.get(key) for key in lost} == {key: [c] for key in lost}  # each finished once, on C
    assert b in {w for workers in finished_on.values() for w in workers}  # B had finished others before
    summary = json.loads((out / "summary.json").read_text())
    assert summary["engine"]["where"] == f"dask scheduler {address}"
    assert summary["engine"]["ran"] == summary["engine"]["tasks"]
    assert without_timings(summary) == without_timings(json.loads((sequential / "summary.json").read_text()))
