"""No callback's exception ends the mixer (nodes/mixer_guard.py): it is counted, warned about (throttled) and
the callback answers with its fallback.

The guard alone: counts per callback, one WARN per callback per period with the number held back, the
fallback's answer, ExternalShutdownException passed through. Then the real MixerNode: every
subscription, timer and service callback it registers is guarded, and a learner that raises inside the
timer tick, a failing checkpoint and a validation that raises are each counted under their own names
while the node goes on answering.
"""

from __future__ import annotations

from typing import Any

import pytest
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from improper_ros.nodes import mixer_node
from improper_ros.nodes.mixer_guard import CallbackGuard
from improper_ros.nodes.mixer_node import MixerNode

DOMAIN_ID = 153  # nothing is spun


class Logger:
    def __init__(self) -> None:
        self.warnings: list[str] = []

    def warn(self, text: str) -> None:
        self.warnings.append(text)


def test_an_exception_is_counted_warned_once_per_period_and_answered_by_the_fallback() -> None:
    now = [0.0]
    logger = Logger()
    guard = CallbackGuard(logger, period=5.0, clock=lambda: now[0])

    def broken(x: int) -> int:
        raise ZeroDivisionError(f"bad {x}")

    wrapped = guard.wrap("state", broken)
    answered = guard.wrap("save", broken, fallback=lambda error, x: f"failed: {error}")
    for step in range(10):
        now[0] = step * 1.0
        assert wrapped(step) is None
    assert answered(7) == "failed: bad 7"
    assert guard.errors == {"state": 10, "save": 1} and guard.total == 11
    state_warnings = [w for w in logger.warnings if "callback state" in w]
    assert len(state_warnings) == 2, "at 0 s and 5 s: one per period"
    assert "(4 more since the last warning)" in state_warnings[1]
    assert guard.diagnostics() == {"callback_errors": 11, "callback_error_save": 1, "callback_error_state": 10,
                                   "last_callback_error": "save: ZeroDivisionError: bad 7"}
    assert guard.wrap("ok", lambda x: x + 1)(1) == 2 and guard.total == 11

    def shutting_down() -> None:
        raise ExternalShutdownException()

    with pytest.raises(ExternalShutdownException):
        guard.wrap("spin", shutting_down)()


def _guarded(callback: Any) -> bool:
    return getattr(callback, "__qualname__", "") == "CallbackGuard.wrap.<locals>.guarded"


@pytest.fixture
def node():
    rclpy.init(args=["--ros-args", "-p", "controllers:=[a,b]", "-p", "command_type:=std_msgs/msg/Float64",
                     "-p", "state_size:=2", "-p", "tick:=timer", "-p", "rate_hz:=20.0",
                     "-p", "checkpoint_path:=/nonexistent/dir/ck.json",
                     "-p", "topics.joystick.topic:=joy_cmd", "-p", "topics.joystick.timeout:=0.5",
                     "-p", "topics.joystick.priority:=100", "-p", "locks.stop.topic:=stop",
                     "-p", "locks.stop.timeout:=0.0", "-p", "locks.stop.priority:=200"], domain_id=DOMAIN_ID)
    mixer = MixerNode()
    try:
        yield mixer
    finally:
        mixer.destroy_node()
        rclpy.try_shutdown()


def test_every_callback_the_mixer_registers_is_guarded(node: MixerNode) -> None:
    topics = {s.topic_name: s.callback for s in node.subscriptions}
    assert {"/state", "/reward", "/controllers/a/command", "/controllers/b/command", "/joy_cmd", "/stop"} <= set(topics)
    # parameter_events is rclpy's own (it keeps use_sim_time in step)
    assert all(_guarded(callback) for topic, callback in topics.items() if topic != "/parameter_events")
    assert node.timers and all(_guarded(timer.callback) for timer in node.timers)
    ours = [s for s in node.services if s.srv_name.endswith(("/save", "/reset"))]
    assert len(ours) == 2 and all(_guarded(s.callback) for s in ours)


def test_a_raising_tick_checkpoint_and_validation_are_counted_and_the_node_goes_on(
        node: MixerNode, monkeypatch: pytest.MonkeyPatch) -> None:
    topics = {s.topic_name: s.callback for s in node.subscriptions}
    topics["/state"](JointState(position=[1.0, 2.0]))
    topics["/controllers/a/command"](Float64(data=1.0))

    def broken_probabilities(state=None):
        raise FloatingPointError("overflow in the policy")

    node.core.learner.probabilities = broken_probabilities
    timer = next(t for t in node.timers if abs(t.timer_period_ns * 1e-9 - 1.0 / 20.0) < 1e-9)
    timer.callback()
    timer.callback()
    assert node.guard.errors == {"timer": 2}

    node.save_checkpoint = lambda: (_ for _ in ()).throw(TypeError("not serialisable"))
    save = next(s for s in node.services if s.srv_name.endswith("/save"))
    response = save.callback(Trigger.Request(), Trigger.Response())
    assert not response.success and response.message == "TypeError: not serialisable"

    def broken_validation(changes, current):
        raise KeyError("command_timeout")

    monkeypatch.setattr(mixer_node, "validate_changes", broken_validation)
    [result] = node.set_parameters([Parameter("command_timeout", value=1.0)])
    assert not result.successful and result.reason == "KeyError: 'command_timeout'"
    assert node.get_parameter("command_timeout").value == 0.5, "a refused change is not applied"
    assert node.guard.errors == {"timer": 2, "save": 1, "validate_parameters": 1}
    topics["/reward"](Float64(data=-1.0))  # the hot path still runs
    assert node.guard.total == 4
