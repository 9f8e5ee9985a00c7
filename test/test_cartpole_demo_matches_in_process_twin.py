"""`improper-ros demo cartpole` as ROS processes learns what its in-process twin
learns: same seed and settings, final softmax(theta) within 0.1 (must-show).

A reduced run (DEMO_STEPS simulator steps, several SPGE updates) keeps the
test near a minute; the full 150,000-step demo is `make demo-cartpole`.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from requirements import require
from strict_json_file import assert_nothing_lost, read_strict_json

require("rclpy")

from improper_ros.experiments.demos.cartpole_demo import (  # noqa: E402
    CartpoleDemoConfig,
    design,
    episode_lengths,
    run_cartpole_demo,
    run_twin,
)
from improper_ros.experiments.paper.cartpole_table import learn_mixture, make_learner, theta_for  # noqa: E402

DEMO_STEPS = 16_000


@pytest.mark.ros
@pytest.mark.slow
def test_ros_demo_ends_within_0_1_of_the_twin(tmp_path) -> None:
    config = CartpoleDemoConfig(steps=DEMO_STEPS, trials=20)
    summary = run_cartpole_demo(config, tmp_path / "runs", domain_id=170 + os.getpid() % 10, timeout=150,
                                progress=False)
    result = summary["cartpole"]
    ros, twin = np.array(result["ros"]["final_mixture"]), np.array(result["twin"]["final_mixture"])
    assert result["ros"]["steps"] == DEMO_STEPS  # one done flag per simulator step, none lost
    assert np.max(np.abs(ros - twin)) < 0.1, (ros, twin)
    # learning happened: SPGE moved theta away from pi(K1) = 0.9
    assert abs(twin[0] - 0.9) > 0.02
    # the report's table and the cartpole section name the same learned mixture, softmax(theta_T), not
    # the perturbed probabilities of the last rollout (those stay in the bag)
    assert summary["mixture_source"] == "softmax(theta_t) from mixer/learning"
    assert [summary["final_probabilities"][k] for k in ("k1", "k2")] == pytest.approx(ros.tolist(), abs=1e-12)
    run = tmp_path / "runs" / "latest"
    for name in ("report.md", "summary.json", "cartpole.json", "pole_angle.png", "probabilities.png",
                 "episode_lengths.png", "learned_mixture.png"):
        assert (run / name).is_file(), name
    assert read_strict_json(run / "cartpole.json")["max_probability_difference"] < 0.1
    # nothing lost: cartpole_sim ran once the recorder was ready, and the recorder drained before the stop
    recording = read_strict_json(run / "summary.json")["recording"]
    assert_nothing_lost(recording, ("/state", "/reward", "/done"))
    assert recording["topics"]["/done"]["by_simulator"] == DEMO_STEPS
    assert "ROS graph vs the in-process twin" in (run / "report.md").read_text()


def test_twin_with_the_rollout_cap_is_the_tables_learning() -> None:
    """With episodes capped at SPGE's rollout length + 1, the continuing protocol of the
    graph (no resets by the learner) is exactly the table's episodic learning."""
    config = CartpoleDemoConfig(steps=12_000)
    gains = design(config)
    twin = run_twin(config, gains)
    from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv

    with CartpoleEnv(CartpoleConfig()) as env:
        table = learn_mixture(env, [gains["K1"], gains["K2"]], make_learner("spge", theta_for(0.9), 0),
                              config.steps, 0, progress=False)
    assert twin["probabilities"] == table["probabilities"]
    assert len(episode_lengths(twin["dones"])) == table["episodes"] - 1  # the last one is unfinished


def test_episode_lengths_from_done_flags() -> None:
    dones = np.array([0, 0, 1, 0, 1, 1, 0], dtype=bool)
    assert episode_lengths(dones).tolist() == [3, 2, 1]
