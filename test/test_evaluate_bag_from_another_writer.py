"""A bag with the mixer's topics written by another writer (mcap-ros2-support, as Foxglove and
other tools write MCAP) evaluates exactly like the same run written by the package's BagWriter."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from mcap_ros2.writer import Writer as McapRos2Writer
from rosbags.typesys import Stores, get_typestore
from test_evaluate_report_numbers import write_mixer_bag

from improper_ros.evaluate.report import write_report

TICKS = 400


def run_data(seed: int = 3) -> dict:
    rng = np.random.default_rng(seed)
    p = np.clip(0.5 + 0.3 * np.cos(np.arange(TICKS) / 60), 0.05, 0.95)
    probabilities = np.stack([p, 1 - p], axis=1)
    selected = (rng.random(TICKS) > p).astype(int)
    queues = rng.integers(0, 9, size=(TICKS, 2)).astype(float)
    return {
        "probabilities": probabilities.tolist(),
        "selected": selected.tolist(),
        "rewards": (-queues.sum(axis=1)).tolist(),
        "states": queues.tolist(),
    }


def write_with_mcap_ros2(path: Path, data: dict) -> None:
    store = get_typestore(Stores.ROS2_JAZZY)
    path.mkdir()
    with open(path / "run.mcap", "wb") as stream:
        writer = McapRos2Writer(stream)
        schemas = {}
        for msgtype in ("std_msgs/msg/Float64MultiArray", "std_msgs/msg/Int32", "std_msgs/msg/Float64",
                        "sensor_msgs/msg/JointState"):
            text, _ = store.generate_msgdef(msgtype, ros_version=2)
            schemas[msgtype] = writer.register_msgdef(msgtype, text)
        for tick in range(TICKS):
            stamp = tick * 10_000_000
            dim = {"label": "serve0,serve1", "size": 2, "stride": 2}
            messages = [
                ("/mixer/probabilities", "std_msgs/msg/Float64MultiArray", stamp,
                 {"layout": {"dim": [dim], "data_offset": 0}, "data": data["probabilities"][tick]}),
                ("/mixer/selected", "std_msgs/msg/Int32", stamp, {"data": data["selected"][tick]}),
                ("/command", "std_msgs/msg/Int32", stamp, {"data": data["selected"][tick]}),
                ("/reward", "std_msgs/msg/Float64", stamp + 1, {"data": data["rewards"][tick]}),
                ("/state", "sensor_msgs/msg/JointState", stamp + 2, {
                    "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
                    "name": ["q0", "q1"], "position": data["states"][tick], "velocity": [], "effort": []}),
            ]
            for topic, msgtype, time_ns, message in messages:
                writer.write_message(topic, schemas[msgtype], message, log_time=time_ns, publish_time=time_ns)
        writer.finish()


def test_other_writer_bag_evaluates_like_ours(tmp_path: Path) -> None:
    data = run_data()
    write_mixer_bag(tmp_path / "ours", data["probabilities"], data["selected"], data["rewards"], data["states"],
                    ["q0", "q1"])
    write_with_mcap_ros2(tmp_path / "theirs", data)
    ours = write_report(tmp_path / "ours", tmp_path / "report_ours", progress=False)
    theirs = write_report(tmp_path / "theirs", tmp_path / "report_theirs", progress=False)
    keys = ("steps", "final_probabilities", "usage", "mean_reward", "discounted_return", "c_t", "mean_backlog")
    for key in keys:
        assert theirs[key] == ours[key], key
    assert ours["steps"] == TICKS
    assert json.loads((tmp_path / "report_theirs" / "summary.json").read_text())["steps"] == TICKS
