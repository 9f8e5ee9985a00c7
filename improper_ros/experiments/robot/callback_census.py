"""Counts every callback a ROS process runs, per node and entity, for a profile of the graph.

Not imported by the package: bench/robot_graph_profile.py copies this file as `sitecustomize.py`
into a folder it puts first on the node processes' PYTHONPATH, with IMPROPER_ROS_CALLBACK_CENSUS
naming the folder the counts go to. Python imports `sitecustomize` at start-up, so every node
process of the graph counts, whichever code tree it runs (the bench compares a baseline commit
with this checkout, and the baseline has no counting of its own).

Once `rclpy.node` is imported, Node.create_subscription, create_timer and create_service wrap the
callback of what they create in a counter (functools.wraps keeps the signature rclpy inspects to
pass the message info or not). rclpy's own /clock subscription (use_sim_time) goes through
create_subscription too. At exit the process writes `<folder>/<pid>.json`:
{node name: {"subscription <topic>" | "timer <period> s (<clock>)" | "service <name>": count}}.
Only the standard library is imported here, and rclpy only when the node imports it.
"""

from __future__ import annotations

import atexit
import functools
import importlib.abc
import importlib.machinery
import json
import os
import sys
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

FOLDER = "IMPROPER_ROS_CALLBACK_CENSUS"
COUNTS: defaultdict[str, Counter] = defaultdict(Counter)


def _counted(counts: Counter, label: str, callback: Any) -> Any:
    @functools.wraps(callback)
    def counted(*args: Any) -> Any:
        counts[label] += 1
        return callback(*args)

    return counted


def _node_counts(node: Any) -> Counter:
    try:
        return COUNTS[node.get_fully_qualified_name()]
    except Exception:  # noqa: BLE001 - a node still being built: counted under its class
        return COUNTS[type(node).__name__]


def _patch(node_class: Any) -> None:
    from rclpy.clock import ClockType

    create_subscription, create_timer = node_class.create_subscription, node_class.create_timer
    create_service = node_class.create_service

    def subscription(self: Any, *args: Any, **kwargs: Any) -> Any:
        entity = create_subscription(self, *args, **kwargs)
        entity.callback = _counted(_node_counts(self), f"subscription {entity.topic_name}", entity.callback)
        return entity

    def timer(self: Any, *args: Any, **kwargs: Any) -> Any:
        entity = create_timer(self, *args, **kwargs)
        clock = "ROS" if entity.clock.clock_type == ClockType.ROS_TIME else "steady"
        label = f"timer {entity.timer_period_ns * 1e-9:.4g} s ({clock} clock)"
        entity.callback = _counted(_node_counts(self), label, entity.callback)
        return entity

    def service(self: Any, *args: Any, **kwargs: Any) -> Any:
        entity = create_service(self, *args, **kwargs)
        entity.callback = _counted(_node_counts(self), f"service {entity.srv_name}", entity.callback)
        return entity

    node_class.create_subscription, node_class.create_timer = subscription, timer
    node_class.create_service = service


class _PatchOnImport(importlib.abc.MetaPathFinder):
    """Patches rclpy.node.Node right after the module is executed."""

    def find_spec(self, name: str, path: Any, target: Any = None) -> Any:
        if name != "rclpy.node":
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        if spec is None or spec.loader is None:
            return None
        execute = spec.loader.exec_module

        def exec_module(module: Any) -> None:
            execute(module)
            _patch(module.Node)

        spec.loader.exec_module = exec_module
        return spec


def _write(folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    counts = {node: dict(sorted(c.items())) for node, c in COUNTS.items()}
    (folder / f"{os.getpid()}.json").write_text(json.dumps(counts, indent=1))


def install(folder: Path) -> None:
    sys.meta_path.insert(0, _PatchOnImport())
    atexit.register(_write, folder)


if __name__ == "sitecustomize" and os.environ.get(FOLDER):
    install(Path(os.environ[FOLDER]))
