"""The mixer with switch_guard ope_lower_bound and a candidate checkpoint from `improper-ros learn`, over DDS.

Two controllers answer each state with their constant (c0: 0, c1: 1); the test process plays the
environment, and answers each forwarded command v with the reward 0.5 v + 0.5 u, u uniform in [0, 1]:
the trusted mixture (0.5, 0.5) earns 0.5 a tick, the candidate (0.4, 0.6) 0.55. Looks come every 10
ticks over segments of 10, so the first look has one segment and cannot switch: the guard is seen
keeping the trusted mixture, then switching once its bound is above the trusted value, each look on
mixer/guard; mixer/probabilities is the trusted mixture up to the switch and the candidate after.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
from requirements import require

require("rclpy")
from mixer_dds_harness import RELIABLE, Harness, controller, mixer  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Float64, Int32, String  # noqa: E402
from test_learn_from_bags import write_run  # noqa: E402

from improper_ros import learn_from_bags  # noqa: E402

pytestmark = pytest.mark.ros

GUARD_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
TRUSTED, CANDIDATE = [0.5, 0.5], [0.4, 0.6]


def test_the_guard_keeps_the_trusted_mixture_until_its_bound_is_above_then_switches(
        ros_domain_id: int, tmp_path: Path) -> None:
    bag = write_run(tmp_path / "bag", 0.5, 200, 0, controllers="c0,c1")
    learned = learn_from_bags([bag], tmp_path / "candidate.json", candidates=[CANDIDATE], horizon=1, progress=False)
    assert learned.probabilities == CANDIDATE

    harness = Harness(ros_domain_id)
    harness.publish_rewards = harness.publish_states = False  # no tick before every look can reach us
    rng = np.random.default_rng(0)
    rewards = harness.node.create_publisher(Float64, "reward", RELIABLE)
    harness.node.create_subscription(
        Int32, "command", lambda m: rewards.publish(Float64(data=0.5 * m.data + 0.5 * rng.random())), RELIABLE)
    looks: list[tuple[float, dict]] = []
    harness.node.create_subscription(String, "mixer/guard", lambda m: looks.append((time.monotonic(),
                                                                                     json.loads(m.data))), GUARD_QOS)
    mix = mixer(ros_domain_id, tmp_path, {
        "controllers": "[c0,c1]", "switch_guard": "ope_lower_bound",
        "guard_candidate": str(tmp_path / "candidate.json"),
        "guard_trusted": "[0.5, 0.5]", "guard_bound": "student_t", "guard_segment": "10", "guard_period": "10",
        "guard_window": "1000", "guard_confidence": "0.95", "reward_limits": "[0.0, 1.0]"})
    processes = [mix, controller("c0", 0, ros_domain_id, tmp_path), controller("c1", 1, ros_domain_id, tmp_path)]
    try:
        harness.wait_for(lambda: all(harness.node.count_publishers(topic) >= 1 for topic in
                                     ("mixer/guard", "mixer/probabilities")), 20.0, "the mixer's guard topics")
        harness.publish_states = True
        harness.ready_to_forward(["c0", "c1"])
        ready = time.monotonic()
        harness.wait_for(lambda: any(look["switched"] for _, look in looks), 60.0, "a look that switches")
        harness.wait_for(lambda: harness.diagnostic("guard_switched") == "True", 5.0, "the switch on /diagnostics")
        switched_at = next(t for t, look in looks if look["switched"])
        harness.wait_for(lambda: sum(t > switched_at + 0.5 for t, _, _ in list(harness.probabilities)) >= 50, 10.0,
                         "50 ticks after the switch")
        assert mix.alive()

        with harness.lock:
            records = [look for _, look in looks]
            # a tick on which a controller was stale draws from the mixture masked to the fresh one (one-hot)
            sent = [p for t, p, _ in harness.probabilities if t > ready]
        probabilities = [p for p in sent if max(p) < 1.0]
        assert len(probabilities) >= 0.9 * len(sent)
        first = next(i for i, look in enumerate(records) if look["switched"])
        kept, switching = records[:first], records[first]
        assert kept, "the guard was seen keeping the trusted mixture first"
        assert all(not look["switched"] and (look["bound"] is None or look["bound"] <= look["trusted_value"])
                   for look in kept)
        assert [look["look"] for look in records[:first + 1]] == list(range(1, first + 2))
        assert switching["bound"] > switching["trusted_value"]
        assert str(tmp_path / "candidate.json") in switching["candidate"]
        assert all(look["switched"] for look in records[first:])
        on_candidate = [bool(np.allclose(p, CANDIDATE)) for p in probabilities]
        assert all(np.allclose(p, TRUSTED) or np.allclose(p, CANDIDATE) for p in probabilities)
        change = on_candidate.index(True)
        assert change > 0 and all(on_candidate[change:]), "trusted until the switch, the candidate from then on"
        assert harness.diagnostic("guard") == "switched"
        assert "Traceback" not in (tmp_path / "mixer.log").read_text(errors="replace")
    finally:
        for process in processes:
            process.stop()
        harness.close()
