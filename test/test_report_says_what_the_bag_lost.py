"""A report's `recording` (evaluate/recording_check.py): per topic, the bag's count against its writer's
(the recorder's sequence-number accounting in metadata.yaml) and the simulator's own (its status on
/diagnostics); summary.json stays strict JSON. Hand-made bags with a robot's labelled Float64MultiArray
state, which the report reads as it reads a JointState."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from strict_json_file import read_strict_json

from improper_ros.bag.accounting import ACCOUNTING_KEY, PUBLISHED, SIMULATOR_STATUS, TopicAccount, accounting_json
from improper_ros.bag.writer import BagWriter
from improper_ros.evaluate.report import write_report

TICKS = 10


def _bag(path: Path, simulator_says: int | None, first_sequence: int = 1, accounting: bool = True) -> Path:
    """TICKS ticks of state, reward, selected and probabilities; the recorder saw the state's writer number
    its messages from first_sequence; the simulator's final status says it sent simulator_says states."""
    with BagWriter(path) as bag:
        types = bag.typestore.types
        for topic, msgtype in [("/state", "std_msgs/msg/Float64MultiArray"), ("/reward", "std_msgs/msg/Float64"),
                               ("/mixer/selected", "std_msgs/msg/Int32"),
                               ("/mixer/probabilities", "std_msgs/msg/Float64MultiArray"),
                               ("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray")]:
            bag.add_topic(topic, msgtype)

        def labelled(values: list[float], labels: str):
            dim = types["std_msgs/msg/MultiArrayDimension"](label=labels, size=len(values), stride=len(values))
            return types["std_msgs/msg/Float64MultiArray"](
                layout=types["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0),
                data=np.array(values, dtype=np.float64))

        state = TopicAccount()
        for tick in range(TICKS):
            stamp = tick * 10_000_000
            bag.write_message("/state", stamp, labelled([0.01 * tick, 0.0, 1.5, 0.0, 0.4],
                                                        "cross_track_error,heading_error,speed,yaw_rate,curvature_ahead"))
            state.note(first_sequence + tick)
            bag.write_message("/reward", stamp + 1, types["std_msgs/msg/Float64"](data=-0.01 * tick))
            bag.write_message("/mixer/selected", stamp + 2, types["std_msgs/msg/Int32"](data=tick % 2))
            bag.write_message("/mixer/probabilities", stamp + 2, labelled([0.5, 0.5], "a,b"))
        if simulator_says is not None:
            key_value = types["diagnostic_msgs/msg/KeyValue"]
            status = types["diagnostic_msgs/msg/DiagnosticStatus"](
                level=b"\x00"[0], name=SIMULATOR_STATUS, message="finished", hardware_id="/diffdrive_sim",
                values=[key_value(key="phase", value="finished"),
                        key_value(key=f"{PUBLISHED}/state", value=str(simulator_says)),
                        key_value(key="sim_seconds", value="0.15"), key_value(key="wall_seconds", value="0.03")])
            header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=0),
                                                  frame_id="")
            bag.write_message("/diagnostics", TICKS * 10_000_000,
                              types["diagnostic_msgs/msg/DiagnosticArray"](header=header, status=[status]))
        if accounting:
            bag.set_custom_data(ACCOUNTING_KEY, accounting_json({"/state": state}))
    return path


def test_a_complete_bag_says_nothing_lost(tmp_path: Path) -> None:
    summary = write_report(_bag(tmp_path / "bag", simulator_says=TICKS), tmp_path / "out", progress=False)
    state = summary["recording"]["topics"]["/state"]
    assert state == {"recorded": TICKS, "by_sequence": TICKS, "by_simulator": TICKS, "lost": 0}
    assert summary["recording"]["complete"] and summary["state_kind"] == "other"
    assert summary["recording"]["simulator"]["sim_per_wall"] == pytest.approx(5.0)
    assert read_strict_json(tmp_path / "out" / "summary.json")["recording"] == summary["recording"]
    assert "- recording: nothing lost (10 messages on 1 checked topics" in (tmp_path / "out" / "report.md").read_text()


def test_the_start_lost_shows_by_sequence_and_the_end_by_the_simulator(tmp_path: Path) -> None:
    started_late = write_report(_bag(tmp_path / "late", simulator_says=TICKS + 4, first_sequence=5),
                                tmp_path / "late_out", progress=False)
    assert started_late["recording"]["topics"]["/state"] == {"recorded": TICKS, "by_sequence": TICKS + 4,
                                                             "by_simulator": TICKS + 4, "lost": 4}
    cut_short = write_report(_bag(tmp_path / "short", simulator_says=TICKS + 2), tmp_path / "short_out",
                             progress=False)
    assert cut_short["recording"]["topics"]["/state"]["lost"] == 2  # the writer's numbers cannot see the end
    assert cut_short["recording"]["lost"] == 2 and not cut_short["recording"]["complete"]
    assert "- recording: 2 messages lost" in (tmp_path / "short_out" / "report.md").read_text()


def test_a_bag_from_another_recorder_is_not_checked(tmp_path: Path) -> None:
    summary = write_report(_bag(tmp_path / "bag", simulator_says=None, accounting=False), tmp_path / "out",
                           progress=False)
    assert summary["recording"]["lost"] is None and not summary["recording"]["complete"]
    assert "recording: not checked" in (tmp_path / "out" / "report.md").read_text()
