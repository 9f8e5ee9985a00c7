"""One outlier reward saturates variant paper's mixture; the mixer says so in one WARN, once.

The real MixerNode, its subscription callbacks called directly (as in the callback fuzz test), with
variant paper and one-transition batches so that every few messages are a cycle. Ordinary rewards
(-1) run actor steps with no warning (the positive control: learning happens and is quiet); one
reward of -1e12 in an actor batch then drives some pi below 1e-9 (measured with this set-up: theta
= [8.33e7, -8.33e7], pi = [1, 0]), and the next /diagnostics round logs the WARN,
naming reward_limits; later rounds log nothing more. With reward_limits set, the same outlier is
rejected and nothing saturates.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import contextmanager

import pytest
import rclpy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from improper_ros.nodes.mixer_node import MixerNode

DOMAIN_ID = 153  # nothing is spun, but the nodes still join a domain: keep off the shared ones
NODE_ARGS = [
    "-p", "controllers:=[a,b]", "-p", "command_type:=std_msgs/msg/Float64", "-p", "state_size:=2",
    "-p", "variant:=paper", "-p", "command_timeout:=3600.0",
    "-p", "actor_batch:=1", "-p", "critic_batch:=1", "-p", "critic_iterations:=1",
]  # fmt: skip


@contextmanager
def mixer(args: list[str]) -> Iterator[MixerNode]:
    rclpy.init(args=["--ros-args", *args], domain_id=DOMAIN_ID)
    node = MixerNode()
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def drive(node: MixerNode, rewards: list[float]) -> None:
    """One lock-step step per reward, in the simulator's order: the reward of the step taken, the
    next state, both controllers' answers to it (the first call's first reward pairs with nothing)."""
    callbacks = {s.topic_name.lstrip("/"): s.callback for s in node.subscriptions}
    for step, reward in enumerate(rewards):
        callbacks["reward"](Float64(data=reward))
        callbacks["state"](JointState(position=[float(step % 3), 1.0]))
        for name in ("a", "b"):
            callbacks[f"controllers/{name}/command"](Float64(data=1.0))


def to_the_actor_phase(node: MixerNode) -> None:
    """Ordinary steps until the next transition (the next reward's) goes to an actor step: an
    outlier in the critic's batch moves w, which critic_init zero then forgets."""
    while node.core.learner.phase != "actor":
        drive(node, [-1.0])


def saturation_warnings(text: str) -> list[str]:
    return [line for line in text.splitlines() if "[WARN]" in line and "mixture saturated" in line]


def test_one_outlier_saturates_the_paper_mixture_and_is_said_once(capfd: pytest.CaptureFixture[str]) -> None:
    with mixer(NODE_ARGS) as node:
        drive(node, [-1.0] * 30)
        node._publish_diagnostics()
        assert node.core.learner.stats()["actor_updates"] >= 5
        assert saturation_warnings(capfd.readouterr().err) == []

        to_the_actor_phase(node)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # exp of a huge theta difference underflows
            drive(node, [-1e12, -1.0, -1.0, -1.0, -1.0, -1.0])
        assert min(node.core.learner.probabilities()) < 1e-9
        for _ in range(3):
            node._publish_diagnostics()
        said = saturation_warnings(capfd.readouterr().err)
        assert len(said) == 1, said
        assert "reward_limits" in said[0]


def test_reward_limits_keep_the_outlier_out() -> None:
    with mixer([*NODE_ARGS, "-p", "reward_limits:=[-100.0, 0.0]"]) as node:
        drive(node, [-1.0] * 30)
        to_the_actor_phase(node)
        drive(node, [-1e12] + [-1.0] * 5)
        assert node.rejected["reward"] == 1
        assert min(node.core.learner.probabilities()) > 0.1
