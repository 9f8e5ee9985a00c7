"""`make demo` defaults, through ROS: queue_sim, two queue_controllers, the mixer and
the recorder as separate processes over DDS. pi(serve0) starts at 0.8 and must end
within 0.05 of the best fixed mixture 0.5; the bag must hold every tick's state,
command and probabilities, and on every topic as many messages as its publisher sent
(summary.json's recording, which must parse as strict JSON).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest
from strict_json_file import assert_nothing_lost, read_strict_json

from improper_ros.bag.reader import read_messages
from improper_ros.experiments.demos.queue_demo import DEMO_TOPICS, run_queue_demo

pytestmark = [pytest.mark.ros, pytest.mark.slow]

STEPS = 20_000  # the demo's default


def test_demo_learns_half_half_and_records_every_tick(tmp_path: Path, ros_domain_id: int) -> None:
    summary = run_queue_demo(STEPS, tmp_path / "runs", ros_domain_id, timeout=600)
    run = Path(summary["run_dir"])
    assert (tmp_path / "runs" / "latest").resolve() == run.resolve()
    for name in ("report.md", "summary.json", "probabilities.png", "backlog.png"):
        assert (run / name).stat().st_size > 0, name
    on_disk = read_strict_json(run / "summary.json")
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
    # nothing lost: queue_sim ran once the recorder was ready, and the recorder drained before the stop
    assert_nothing_lost(on_disk["recording"], ("/state", "/reward"))
    assert on_disk["recording"]["topics"]["/reward"]["by_simulator"] == STEPS
    assert set(on_disk["recording"]["topics"]) == set(DEMO_TOPICS)
