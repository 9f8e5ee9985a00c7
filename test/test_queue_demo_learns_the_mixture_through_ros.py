"""`make demo` defaults, through ROS: queue_sim, two queue_controllers, the mixer and
the recorder as separate processes over DDS. pi(serve0) starts at 0.8 and must end
within 0.05 of the best fixed mixture 0.5; the bag must hold every tick's state,
command and probabilities.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pytest

from improper_ros.bag.reader import read_messages
from improper_ros.experiments.demos.queue_demo import run_queue_demo

pytestmark = [pytest.mark.ros, pytest.mark.slow]

STEPS = 20_000  # the demo's default


def test_demo_learns_half_half_and_records_every_tick(tmp_path: Path, ros_domain_id: int) -> None:
    summary = run_queue_demo(STEPS, tmp_path / "runs", ros_domain_id, timeout=600)
    run = Path(summary["run_dir"])
    assert (tmp_path / "runs" / "latest").resolve() == run.resolve()
    for name in ("report.md", "summary.json", "probabilities.png", "backlog.png"):
        assert (run / name).stat().st_size > 0, name
    on_disk = json.loads((run / "summary.json").read_text())
    assert on_disk["steps"] == STEPS
    assert abs(on_disk["final_probabilities"]["serve0"] - 0.5) < 0.05, on_disk["final_probabilities"]
    assert set(on_disk["usage"]) == {"serve0", "serve1"}
    assert on_disk["mean_backlog"] is not None

    counts: Counter[str] = Counter()
    state_stamps = set()
    for message in read_messages(run / "bag", ["/state", "/command", "/mixer/probabilities", "/mixer/selected"]):
        counts[message.topic] += 1
        if message.topic == "/state":
            stamp = message.message.header.stamp
            state_stamps.add((stamp.sec, stamp.nanosec))
    # one command, one selection and one probability vector per tick
    assert counts["/command"] == counts["/mixer/selected"] == counts["/mixer/probabilities"] == STEPS
    # a state for every slot (the last slot's state is not published: the sim stops after it)
    assert len(state_stamps) >= STEPS
