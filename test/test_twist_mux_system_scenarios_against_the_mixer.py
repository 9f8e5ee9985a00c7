"""twist_mux's own system-test scenarios, over DDS, against the mixer without learned controllers.

The mixer runs as a process on twist_mux's test/system_config.yaml unchanged
(inputs: priorities 5/1/10, timeouts 0.7/0/0.3; locks: 255 with timeout 0.5,
10 with timeout 0), only its node name remapped. As in twist_mux's launch test,
lock_1 is fed "false" at 20 Hz unless a scenario stops it. Between scenarios
everything is reset and left to time out, as twist_mux's tearDown does.

twist_mux's test uses Twist (use_stamped false); the zero_on_lock case runs
with the default TwistStamped, whose zero must carry the current time.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from requirements import require

require("rclpy")
from std_msgs.msg import Bool  # noqa: E402
from twist_mux_harness import RatePublishers, TwistStamped, twist, twist_mux_process  # noqa: E402

pytestmark = pytest.mark.ros

# twist_mux's MESSAGE_TIMEOUT: time a message may take to reach the mixer and come back, on a loaded machine
SETTLE = 0.3
TOPIC_TIMEOUT = 1.0  # >= the highest timeout in the configuration
FALSE, TRUE = Bool(data=False), Bool(data=True)


def start(domain: int, logs: Path, parameters: dict[str, str], output_type: type) -> tuple[RatePublishers, object]:
    world = RatePublishers(domain, output_type)
    world.pub("lock_1", FALSE, rate=20)
    mux = twist_mux_process(domain, logs, parameters)
    world.wait_for(lambda: world.node.count_subscribers("vel_3") and world.node.count_publishers("command"),
                   20.0, "the mixer's inputs and output")
    world.wait_for(lambda: world.active, 5.0, "the latched mixer/active")
    return world, mux


def reset(world: RatePublishers) -> None:
    for topic in ("vel_1", "vel_2", "vel_3"):
        world.pub(topic, twist())
    world.pub("lock_2", FALSE)
    world.pub("lock_1", FALSE, rate=20)
    time.sleep(SETTLE + TOPIC_TIMEOUT)


def test_twist_mux_scenarios(tmp_path: Path, ros_domain_id: int) -> None:
    world, mux = start(ros_domain_id, tmp_path, {"use_stamped": "false"}, type(twist()))
    try:
        # one input forwarded
        t = twist(2.0)
        sent = time.monotonic()
        world.pub("vel_1", t, rate=5)
        world.wait_for_message(t, sent)
        reset(world)

        # nothing published without input, watched once the graph forwarded (just above): twist_mux
        # forwards from its input callbacks only, so with every input quiet `command` stays quiet, while
        # the mixer's statuses (1 Hz) show it running through the window
        quiet = time.monotonic()
        before = world.status_after(quiet)
        after = world.status_after(quiet + 2 * SETTLE + 1.0)
        assert world.since(quiet) == [], "twist_mux should not be publishing without any input"
        forwarded = [key for key in before if key.startswith("forwarded ")]
        assert forwarded and all(after[key] == before[key] for key in forwarded)

        # a higher priority takes over, then falls back once it times out
        t1, t2 = twist(2.0), twist(0.0, 1.0)
        world.pub("vel_1", t1, rate=5)
        world.wait_for_message(t1, time.monotonic())
        since = time.monotonic()
        world.pub("vel_3", t2, rate=10)
        taken = world.wait_for_message(t2, since)
        time.sleep(0.6)
        world.stop("vel_3")
        stopped = time.monotonic()
        assert all(m == t2 for m in world.since(taken, stopped)), "input3 (10) must hold over input1 (5)"
        back = world.wait_for_message(t1, stopped)
        assert back - stopped < 0.3 + 0.2 + SETTLE, "input3 times out after 0.3 s; input1 comes at 5 Hz"
        reset(world)

        # a lock masks the lower priorities, not its own
        world.pub("vel_1", t1, rate=5)
        world.pub("vel_3", t2, rate=10)
        world.wait_for_message(t2, time.monotonic())
        world.pub("lock_2", TRUE)
        world.stop("vel_3")
        locked = time.monotonic()
        time.sleep(TOPIC_TIMEOUT)
        assert world.since(locked + SETTLE) == [], "lock_2 (10) must mask input1 (5) once input3 is gone"
        world.pub("vel_3", t2, rate=10)
        own = world.wait_for_message(t2, time.monotonic())
        time.sleep(0.5)
        assert all(m == t2 for m in world.since(own)), "input3 (10) is not masked by lock_2 (10)"
        status = world.status_after(time.monotonic())  # as twist_mux reports it
        assert status["current priority"] == "10"
        assert status["lock locks.emergency_10"] == " locked (listening to lock_2 @ 0.000000s with priority #10)"
        assert status["lock locks.emergency_255"].startswith(" free")
        assert status["velocity topics.input1"] == " masked (listening to vel_1 @ 0.700000s with priority #5)"
        assert status["velocity topics.input3"].startswith(" unmasked")
        assert status["active"] == "input3"
        world.stop("vel_3")
        world.pub("lock_2", FALSE)
        world.wait_for_message(t1, time.monotonic(), timeout=3.0)
        reset(world)

        # an expired lock masks everything: lock_1 (255, timeout 0.5) loses its publisher
        world.pub("vel_3", t2, rate=10)
        world.wait_for_message(t2, time.monotonic())
        world.stop("lock_1")
        silent = time.monotonic()
        time.sleep(0.5 + TOPIC_TIMEOUT)
        assert world.since(silent + 0.5 + SETTLE) == [], "an expired lock at 255 masks every input"
        world.pub("lock_1", FALSE, rate=20)
        world.wait_for_message(t2, time.monotonic())
        assert mux.alive()
    finally:
        mux.stop()
        world.close()


def test_zero_on_lock_publishes_exactly_one_stamped_zero(tmp_path: Path, ros_domain_id: int) -> None:
    world, mux = start(ros_domain_id, tmp_path, {"zero_on_lock": "true"}, TwistStamped)
    try:
        t1 = twist(2.0)
        world.pub("vel_1", t1, rate=10)
        world.wait_for(lambda: any(m.twist == t1 for m in world.since(0.0)), 5.0, "input1 forwarded")
        for _ in range(2):  # once per engagement
            world.pub("lock_2", TRUE)
            engaged = time.monotonic()
            time.sleep(1.0)
            after = world.since(engaged - 0.05)
            zeros = [m for m in after if m.twist == twist()]
            assert len(zeros) == 1, f"exactly one zero when lock_2 masks input1, got {len(zeros)}"
            assert after[-1].twist == twist(), "nothing of input1 after the zero"
            stamp = zeros[0].header.stamp.sec + zeros[0].header.stamp.nanosec * 1e-9
            assert abs(stamp - time.time()) < 2.0, "the zero carries the current time"
            world.pub("lock_2", FALSE)
            released = time.monotonic()
            world.wait_for(lambda r=released: any(m.twist == t1 for m in world.since(r)), 3.0, "input1 again")
    finally:
        mux.stop()
        world.close()
