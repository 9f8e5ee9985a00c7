"""The evaluation report of a small, hand-made mixer bag has hand-checkable numbers."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from improper_ros.bag.writer import BagWriter
from improper_ros.evaluate.report import write_report


def write_mixer_bag(
    path: Path,
    probabilities: list[list[float]],
    selected: list[int],
    rewards: list[float],
    states: list[list[float]],
    state_names: list[str],
    namespace: str = "",
    diagnostics: list[str] = (),
    controllers: str = "serve0,serve1",
    thetas: list[list[float]] | None = None,
) -> None:
    """One tick = probabilities, selected, reward, state (and mixer/learning's theta with `thetas`), 10 ms apart."""
    prefix = f"/{namespace}/" if namespace else "/"
    with BagWriter(path) as bag:
        types = bag.typestore.types
        for topic, msgtype in [
            ("mixer/probabilities", "std_msgs/msg/Float64MultiArray"),
            ("mixer/selected", "std_msgs/msg/Int32"),
            ("reward", "std_msgs/msg/Float64"),
            ("state", "sensor_msgs/msg/JointState"),
            ("command", "std_msgs/msg/Int32"),
        ]:
            bag.add_topic(prefix + topic, msgtype)
        bag.add_topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray")
        if thetas is not None:
            bag.add_topic(prefix + "mixer/learning", "std_msgs/msg/Float64MultiArray")
        header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="")
        dimension = types["std_msgs/msg/MultiArrayDimension"](
            label=controllers, size=len(probabilities[0]), stride=len(probabilities[0])
        )
        layout = types["std_msgs/msg/MultiArrayLayout"](dim=[dimension], data_offset=0)
        for tick in range(len(selected)):
            stamp = tick * 10_000_000
            bag.write_message(
                prefix + "mixer/probabilities",
                stamp,
                types["std_msgs/msg/Float64MultiArray"](
                    layout=layout, data=np.array(probabilities[tick], dtype=np.float64)
                ),
            )
            if thetas is not None:  # the mixer's labels: theta per controller, then the learner's statistics
                labels = ",".join([*(f"theta_{n}" for n in controllers.split(",")), "td_error_scale", "steps"])
                learning = types["std_msgs/msg/MultiArrayLayout"](dim=[types["std_msgs/msg/MultiArrayDimension"](
                    label=labels, size=len(thetas[tick]) + 2, stride=len(thetas[tick]) + 2)], data_offset=0)
                bag.write_message(prefix + "mixer/learning", stamp, types["std_msgs/msg/Float64MultiArray"](
                    layout=learning, data=np.array([*thetas[tick], 0.5, float(tick)], dtype=np.float64)))
            chosen = types["std_msgs/msg/Int32"](data=selected[tick])
            bag.write_message(prefix + "mixer/selected", stamp, chosen)
            bag.write_message(prefix + "command", stamp, chosen)
            reward = types["std_msgs/msg/Float64"](data=rewards[tick])
            bag.write_message(prefix + "reward", stamp + 1, reward)
            empty = np.array([], dtype=np.float64)
            state = types["sensor_msgs/msg/JointState"](
                header=header,
                name=state_names,
                position=np.array(states[tick], dtype=np.float64),
                velocity=empty,
                effort=empty,
            )
            bag.write_message(prefix + "state", stamp + 2, state)
        for index, value in enumerate(diagnostics):
            key_value = types["diagnostic_msgs/msg/KeyValue"]
            status = types["diagnostic_msgs/msg/DiagnosticStatus"](
                level=b"\x00"[0],
                name="mixer",
                message="ok",
                hardware_id="",
                values=[key_value(key="stale_commands", value=value)],
            )
            array = types["diagnostic_msgs/msg/DiagnosticArray"](header=header, status=[status])
            bag.write_message("/diagnostics", index, array)


def _ten_tick_queue_bag(path: Path, namespace: str = "") -> None:
    selected = [0, 1, 0, 0, 1, 0, 0, 0, 1, 0]
    probabilities = [[0.5, 0.5], [0.2, 0.8], [0.6, 0.4]] + [[0.995, 0.005]] * 7
    write_mixer_bag(
        path,
        probabilities,
        selected,
        rewards=[1.0, 1.0, 1.0] + [0.0] * 7,
        states=[[t, 2 * t] for t in range(10)],
        state_names=["q0", "q1"],
        namespace=namespace,
        diagnostics=["3", "5", "4"],
    )


def test_ten_tick_queue_run_gives_exact_summary(tmp_path: Path) -> None:
    _ten_tick_queue_bag(tmp_path / "bag")

    summary = write_report(tmp_path / "bag", tmp_path / "out", progress=False)

    assert summary["steps"] == 10
    assert summary["usage"] == {"serve0": 0.7, "serve1": 0.3}
    assert summary["final_probabilities"] == {"serve0": 0.995, "serve1": 0.005}
    # support = {serve0} (0.005 < 0.01); running min of p(serve0): 0.5, 0.2, 0.2, ...
    assert summary["c_t_support"] == ["serve0"]
    assert summary["c_t"] == 0.2
    assert summary["mean_reward"] == pytest.approx(0.3)
    assert summary["discounted_return"] == pytest.approx(1 + 0.9 + 0.81)
    # last 20% of 10 states: totals 8+16=24 and 9+18=27
    assert summary["mean_backlog"] == pytest.approx(25.5)
    assert summary["state_kind"] == "queues"
    assert summary["diagnostics"] == {"stale_commands": 5.0}
    assert summary["damage"] is None
    on_disk = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert on_disk == summary
    for name in ("probabilities.png", "backlog.png", "reward.png", "usage.png"):
        assert (tmp_path / "out" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"]({name})" in (tmp_path / "out" / "report.md").read_text()
    assert not (tmp_path / "out" / "pole_angle.png").exists()


def test_final_and_c_t_are_the_learned_mixture_not_the_sampling_probabilities(tmp_path: Path) -> None:
    """An SPGE-like run: each tick was sampled with a perturbed mixture (+-0.15 around pi_theta), and the
    last two ticks with a stale controller excluded (p = 0 for it). The report's final mixture and c_t
    are pi_theta_t = softmax(theta_t); the sampling probabilities are kept, under their own name."""
    thetas = [[0.0, 0.0], [0.2, 0.0], [np.log(3), 0.0], [np.log(3), 0.0]]  # pi(serve0): 0.5, 0.55, 0.75, 0.75
    sampled = [[0.65, 0.35], [0.4, 0.6], [1.0, 0.0], [1.0, 0.0]]  # perturbed, then restricted
    write_mixer_bag(tmp_path / "bag", sampled, [0, 1, 0, 0], rewards=[0.0] * 4, states=[[0, 0]] * 4,
                    state_names=["q0", "q1"], thetas=thetas)
    summary = write_report(tmp_path / "bag", tmp_path / "out", progress=False)
    assert summary["final_probabilities"] == pytest.approx({"serve0": 0.75, "serve1": 0.25})
    assert summary["mixture_source"] == "softmax(theta_t) from mixer/learning"
    assert summary["last_sampling_probabilities"] == {"serve0": 1.0, "serve1": 0.0}
    # support of the learned mixture: both; min over ticks of min_i pi_theta_t(i) = 0.25 (the sampling's: 0)
    assert summary["c_t_support"] == ["serve0", "serve1"]
    assert summary["c_t"] == pytest.approx(0.25)
    report = (tmp_path / "out" / "report.md").read_text()
    assert "| serve0 | 0.75 | 1 | 0.75 |" in report and "c_t on pi_theta_t" in report

    without = tmp_path / "other"  # a bag without mixer/learning says what its numbers are
    write_mixer_bag(without, sampled, [0, 1, 0, 0], rewards=[0.0] * 4, states=[[0, 0]] * 4, state_names=["q0", "q1"])
    fallback = write_report(without, tmp_path / "out2", progress=False)
    assert fallback["final_probabilities"] == {"serve0": 1.0, "serve1": 0.0}
    assert fallback["mixture_source"].startswith("mixer/probabilities (no mixer/learning")


def test_namespaced_topics_and_custom_gamma(tmp_path: Path) -> None:
    _ten_tick_queue_bag(tmp_path / "bag", namespace="robot1")

    summary = write_report(tmp_path / "bag", tmp_path / "out", gamma=0.5, progress=False)

    assert summary["topics"]["mixer/selected"] == "/robot1/mixer/selected"
    assert summary["usage"] == {"serve0": 0.7, "serve1": 0.3}
    assert summary["discounted_return"] == pytest.approx(1 + 0.5 + 0.25)


def test_cartpole_state_plots_pole_angle_and_upright_fraction(tmp_path: Path) -> None:
    thetas = [0.0, 0.1, -0.15, 0.3, -0.25]  # 3 of 5 within 12 degrees (0.2095 rad)
    write_mixer_bag(
        tmp_path / "bag",
        probabilities=[[0.5, 0.5]] * 5,
        selected=[0, 1, 0, 1, 1],
        rewards=[-1.0] * 5,
        states=[[0.0, theta] for theta in thetas],
        state_names=["x", "theta"],
        controllers="lqr_a,lqr_b",
    )

    summary = write_report(tmp_path / "bag", tmp_path / "out", progress=False)

    assert summary["state_kind"] == "cartpole"
    assert summary["upright_fraction"] == pytest.approx(0.6)
    assert summary["mean_backlog"] is None
    assert summary["usage"] == {"lqr_a": 0.4, "lqr_b": 0.6}
    assert summary["c_t"] == 0.5
    assert (tmp_path / "out" / "pole_angle.png").exists()
    assert not (tmp_path / "out" / "backlog.png").exists()


@pytest.mark.slow
def test_twenty_thousand_tick_bag_reports_in_seconds(tmp_path: Path) -> None:
    ticks = 20_000
    rng = np.random.default_rng(0)
    p0 = np.linspace(0.5, 0.9, ticks)
    write_mixer_bag(
        tmp_path / "bag",
        probabilities=np.column_stack([p0, 1 - p0]).tolist(),
        selected=(rng.random(ticks) > p0).astype(int).tolist(),
        rewards=(-rng.random(ticks)).tolist(),
        states=rng.integers(0, 10, size=(ticks, 2)).tolist(),
        state_names=["q0", "q1"],
    )

    start = time.perf_counter()
    summary = write_report(tmp_path / "bag", tmp_path / "out", progress=False)
    elapsed = time.perf_counter() - start

    print(f"report of {ticks} ticks took {elapsed:.2f} s")
    assert summary["steps"] == ticks
    assert summary["c_t"] == pytest.approx(0.1)
    assert elapsed < 10
