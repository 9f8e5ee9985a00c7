"""The tiny paper pipeline on 1 and on 2 worker processes writes the same summary (timings aside), and a
run killed midway, restarted on the same --out, runs only the missing trials and gets that summary too.

Measured (2 cores, shared with other work): the tiny pipeline is 72 tasks; 1 worker 26 s, 2 workers
24 s; the killed run had cached 20 or more tasks, the restart ran the rest.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from paper_summaries import cached_tasks, without_timings


def _paper(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "improper_ros.experiments.cli.paper", "--out", str(out), "--tiny", "--quiet", *extra]


def _summary(out: Path) -> dict[str, Any]:
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    out = tmp_path_factory.mktemp("one")
    subprocess.run(_paper(out, "--workers", "1"), check=True, timeout=300)
    return _summary(out)


def test_two_workers_give_the_summary_of_one(one_worker: dict[str, Any], tmp_path: Path) -> None:
    subprocess.run(_paper(tmp_path, "--workers", "2"), check=True, timeout=300)
    two = _summary(tmp_path)
    assert two["engine"]["where"] == "2 local worker process(es)" and two["engine"]["ran"] == two["engine"]["tasks"]
    assert without_timings(two) == without_timings(one_worker)


def test_in_process_run_gives_the_summary_of_the_workers(one_worker: dict[str, Any], tmp_path: Path) -> None:
    subprocess.run(_paper(tmp_path, "--workers", "0", "--no-cache"), check=True, timeout=300)
    assert without_timings(_summary(tmp_path)) == without_timings(one_worker)


def test_a_killed_run_restarted_runs_only_what_is_missing(one_worker: dict[str, Any], tmp_path: Path) -> None:
    run = subprocess.Popen(_paper(tmp_path, "--workers", "1"), start_new_session=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    cache = tmp_path / ".trials"
    deadline = time.monotonic() + 240
    try:
        while cached_tasks(cache) < 20:
            assert run.poll() is None, "the run ended before it could be killed midway"
            assert time.monotonic() < deadline, "the run cached no 20 trials in 240 s"
            time.sleep(0.05)
    finally:
        os.killpg(run.pid, signal.SIGKILL)  # the client and its worker processes, mid-run
        run.wait()
    assert not (tmp_path / "summary.json").exists()
    kept = cached_tasks(cache)
    total = one_worker["engine"]["tasks"]
    assert 20 <= kept < total

    subprocess.run(_paper(tmp_path, "--workers", "1"), check=True, timeout=300)
    resumed = _summary(tmp_path)
    assert resumed["engine"]["cached"] == kept and resumed["engine"]["refused_cache_entries"] == []
    assert resumed["engine"]["ran"] == total - kept
    assert without_timings(resumed) == without_timings(one_worker)
