"""CPU per take from a subscription, deserialised vs raw (CDR bytes), for three message types.

    .venv/bin/python bench/raw_take_cost.py --messages 2000

What a mixer that takes its M answers raw (and deserialises only the one it forwards) saves per answer;
run it inside your own network namespace (DDS isolation), like every ROS bench here.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import rclpy  # noqa: E402
from geometry_msgs.msg import Twist  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Int32  # noqa: E402

from improper_ros.nodes.rclpy_private import take  # noqa: E402

MESSAGES = {"Int32": Int32(data=1), "Twist": Twist(),
            "JointState": JointState(name=["x", "theta"], position=[0.1, 0.2], velocity=[0.3, 0.4])}


def cpu_us_each(work, count: int) -> float:
    start = time.process_time()
    for _ in range(count):
        work()
    return (time.process_time() - start) / count * 1e6


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=2000, help="messages per measurement (at most the depth)")
    args = parser.parse_args()
    count = min(args.messages, 5000)
    qos = QoSProfile(depth=count, reliability=ReliabilityPolicy.RELIABLE)
    rclpy.init()
    node = rclpy.create_node("raw_take_cost")
    print(f"{'type':12} {'take us':>8} {'raw take us':>12}")
    for name, message in MESSAGES.items():
        kind = type(message)
        publisher = node.create_publisher(kind, f"cost_{name}", qos)
        typed = node.create_subscription(kind, f"cost_{name}", lambda m: None, qos)
        raw = node.create_subscription(kind, f"cost_{name}", lambda m: None, qos, raw=True)
        while publisher.get_subscription_count() < 2:
            time.sleep(0.05)
        for _ in range(count):
            publisher.publish(message)
        time.sleep(0.5)  # every message delivered to both subscriptions
        take_us = cpu_us_each(lambda s=typed: take(s), count)
        raw_us = cpu_us_each(lambda s=raw: take(s), count)
        print(f"{name:12} {take_us:8.1f} {raw_us:12.1f}")
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
