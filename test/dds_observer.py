"""Set-up and teardown of the DDS tests, in one place.

ObserverNode   the test process's own node: an rclpy context on the test's ROS_DOMAIN_ID, one node, an
               executor (spun on a background thread after spin(), or stepped by the test with
               spin_once) and a lock for what its callbacks record; close() stops and destroys it all
started        node processes of a test, on the test's ROS_DOMAIN_ID (the ros_domain_id fixture sets it) with
               this checkout first on the path, stopped however the test ends (SIGTERM, SIGKILL after 10 s)
mixer_statuses the mixer's statuses in a /diagnostics message, each as {key: value}
"""

from __future__ import annotations

import os
import subprocess
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from types import TracebackType

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor

REPO = Path(__file__).resolve().parents[1]
MIXER_STATUS = "improper_ros: mixer"


class ObserverNode:
    def __init__(self, name: str, domain: int) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.context)
        self.lock = threading.Lock()
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread: threading.Thread | None = None

    def spin(self) -> None:
        """Spin on a background thread from now on (call it once the subscriptions exist)."""
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()

    def close(self) -> None:
        self.executor.shutdown()
        if self._thread is not None:
            self._thread.join(timeout=5)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> ObserverNode:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close()


@contextmanager
def started(commands: Sequence[Sequence[str]]) -> Iterator[list[subprocess.Popen]]:
    """Each command as a process in the checkout; all stopped when the block ends."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")])))
    processes = [subprocess.Popen(list(command), env=env, cwd=REPO) for command in commands]
    try:
        yield processes
    finally:
        for process in processes:
            process.terminate()
        for process in processes:
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def mixer_statuses(msg: DiagnosticArray) -> list[dict[str, str]]:
    return [{kv.key: kv.value for kv in status.values} for status in msg.status if status.name == MIXER_STATUS]
