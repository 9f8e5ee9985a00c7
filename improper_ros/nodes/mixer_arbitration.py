"""twist_mux's job inside the mixer node: override inputs, locks, the `active` topic, per-source diagnostics.

The decisions are core/arbitration.py's; this module only wires them to ROS:

- one subscription per `topics.<name>` input (the output's message type, as
  twist_mux subscribes in its own) and per `locks.<name>` lock (Bool), on the
  node's hot path: an override message is forwarded from its own callback,
  one hop, as twist_mux does;
- the learned mixture, when there is one, is the input `mixture`: the core
  asks `mixture_hold` before every decision, and hears `on_override_forward`
  for every message forwarded in its place;
- `mixer/active` (std_msgs/String, transient local, as cmd_vel_mux latches
  its `active`): the input being forwarded, or "idle" (also when the mixture
  would win but forwards nothing: no fresh controller, or no state to answer);
- with `zero_on_lock`, one zero command when a lock starts masking the input
  being forwarded;
- a status per twist_mux's diagnostics: every input masked or unmasked, every
  lock locked or free, the current (lock) priority.

Expiry changes the winner without any message, so a 50 Hz check follows the
active input (and the zero_on_lock brake of a lock that times out).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.callback_groups import CallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Bool, String

from improper_ros.core.arbitration import MIXTURE, ActiveChange, Arbiter, Hold
from improper_ros.core.mixer_core import MixerCore
from improper_ros.nodes.arbitration_parameters import ArbitrationConfig
from improper_ros.nodes.message_adapters import InputRejected, check_command

# twist_mux subscribes with the system defaults (reliable, keep last) and publishes keep-last 1
INPUT_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
# a late subscriber (a dashboard, a bag) must see who is driving now
ACTIVE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
CHECK_PERIOD = 0.02  # seconds between expiry checks
IDLE = "idle"
Guard = Callable[[str, Callable[..., Any]], Callable[..., Any]]


def finite_command(msg: Any) -> bool:
    """No NaN or inf in a command (message_adapters.check_command without limits)."""
    try:
        check_command(msg)
    except InputRejected:
        return False
    return True


class MixerArbitration:
    """The arbitration of one mixer node; `mixture` is its MixerCore, None without learned controllers."""

    def __init__(
        self,
        node: Node,
        config: ArbitrationConfig,
        mixture: MixerCore | None,
        now: Callable[[], float],
        mixture_priority: int,
        zero_on_lock: bool,
        callback_group: CallbackGroup | None = None,
        guard: Guard = lambda name, callback: callback,
    ) -> None:
        self.node = node
        self.guard = guard  # wraps each callback (nodes/mixer_guard.py: an exception is counted, not fatal)
        self.mixture = mixture
        self.now = now
        self.callback_group = callback_group
        self.arbiter = Arbiter(config.inputs, config.locks, mixture_priority if mixture else None, zero_on_lock)
        self.overriding = bool(config.inputs or config.locks)
        self.forwarded = {source.name: 0 for source in self.arbiter.inputs}
        self.rejected = 0
        self.zero_commands = 0
        self.active_changes = 0
        self._publish: Callable[[Any], None] | None = None
        self._zero: Callable[[], Any] | None = None
        self.suspended = False  # a managed mixer that is not active forwards no input (mixer_lifecycle)
        # whether the mixture has states to answer (the node says; e.g. none for state_timeout in lock-step)
        self.mixture_live: Callable[[], bool] = lambda: True
        self._subscriptions: list[Any] = []
        self.active_pub = node.create_publisher(String, "mixer/active", ACTIVE_QOS)
        self.active_pub.publish(String(data=IDLE))
        for lock in self.arbiter.locks:
            self._subscriptions.append(node.create_subscription(
                Bool, lock.topic, guard(f"lock_{lock.name}", lambda msg, name=lock.name: self._on_lock(name, msg)),
                INPUT_QOS,
                callback_group=callback_group,
            ))
        for warning in config.warnings:
            node.get_logger().warn(warning)
        for source in self.arbiter.inputs:
            timeout = f"{source.timeout:g} s" if source.timeout > 0 else "none"
            node.get_logger().info(
                f"input {source.name!r} on {source.topic}: timeout {timeout}, priority {source.clamped_priority}"
            )
        self.node.create_timer(
            CHECK_PERIOD, guard("arbitration_check", self._check), clock=Clock(clock_type=ClockType.STEADY_TIME),
            callback_group=callback_group,
        )

    # --- wiring -------------------------------------------------------------
    def connect(self, input_type: type, publish: Callable[[Any], None], zero: Callable[[], Any]) -> None:
        """Subscribe the inputs once the output type is known; publish(msg) puts a message on `command`."""
        self._publish, self._zero = publish, zero
        for source in self.arbiter.inputs:
            self._subscriptions.append(self.node.create_subscription(
                input_type, source.topic,
                self.guard(f"input_{source.name}", lambda msg, name=source.name: self._on_input(name, msg)), INPUT_QOS,
                callback_group=self.callback_group,
            ))

    @property
    def gate(self) -> Callable[[float], Hold | None] | None:
        """The core's gate; None when nothing can ever hold the mixture off (no inputs, no locks)."""
        return self.mixture_hold if self.overriding else None

    def mixture_hold(self, now: float) -> Hold | None:
        return self.arbiter.mixture_hold(now, self._mixture_fresh(now))

    def set_mixture_priority(self, priority: int) -> None:
        if self.mixture is not None:
            self.arbiter.mixture_priority = priority

    def set_zero_on_lock(self, enabled: bool) -> None:
        self.arbiter.zero_on_lock = enabled

    # --- messages -----------------------------------------------------------
    def _mixture_fresh(self, now: float) -> bool:
        # a suspended mixture (a managed mixer not active), or one without states to answer, forwards
        # nothing: no candidate, so the inputs below it may win and `mixer/active` says idle
        mixture = self.mixture
        if mixture is None or mixture.suspended:
            return False
        return mixture.has_fresh_controller(now) and self.mixture_live()

    def _on_input(self, name: str, msg: Any) -> None:
        if not finite_command(msg):
            self.rejected += 1
            self.node.get_logger().warn(f"rejected a command with NaN or inf from input {name!r}",
                                        throttle_duration_sec=5.0)
            return
        now = self.now()
        fresh = self._mixture_fresh(now)
        if self.arbiter.on_input(name, now, fresh) and not self.suspended:
            self._publish(msg)
            self.forwarded[name] += 1
            if self.mixture is not None:
                self.mixture.on_override_forward(now, Hold("overridden", name))
        self.refresh(now, fresh)

    def _on_lock(self, name: str, msg: Bool) -> None:
        now = self.now()
        self.arbiter.on_lock(name, bool(msg.data), now)
        self.refresh(now)

    def _check(self) -> None:
        self.refresh(self.now())

    def refresh(self, now: float, mixture_fresh: bool | None = None) -> ActiveChange | None:
        """Follow the active input: publish `mixer/active` on a change, and the zero_on_lock brake."""
        fresh = self._mixture_fresh(now) if mixture_fresh is None else mixture_fresh
        change = self.arbiter.refresh(now, fresh)
        if change is None:
            return None
        if change.brake and self._publish is not None and not self.suspended:
            self._publish(self._zero())
            self.zero_commands += 1
            if self.mixture is not None:
                self.mixture.on_override_forward(now)
            self.node.get_logger().info(f"{change.previous} masked by a lock: one zero command published")
        self.active_changes += 1
        if not self.suspended:
            self.active_pub.publish(String(data=change.current or IDLE))
        return change

    def set_suspended(self, suspended: bool) -> None:
        """Forward no input while suspended; `mixer/active` then says idle, and names the winner again after."""
        self.suspended = suspended
        active = None if suspended else self.arbiter.active
        self.active_pub.publish(String(data=active or IDLE))

    # --- diagnostics --------------------------------------------------------
    def status(self, now: float) -> DiagnosticStatus:
        """twist_mux's "Twist mux status" (diagnostic_updater names it "<node>: <task>"), plus counters."""
        fresh = self._mixture_fresh(now)
        lock_priority = self.arbiter.lock_priority(now)
        values: list[tuple[str, Any]] = []
        for source in self.arbiter.inputs:
            masked = self.arbiter.masked(source.name, now)
            values.append((
                f"velocity topics.{source.name}",
                f" {'masked' if masked else 'unmasked'} (listening to {source.topic} @ {source.timeout:f}s "
                f"with priority #{source.clamped_priority})",
            ))
        if self.mixture is not None:
            masked = self.arbiter.masked(MIXTURE, now, fresh)
            values.append((
                f"velocity {MIXTURE}",
                f" {'masked' if masked else 'unmasked'} (learned controllers {','.join(self.mixture.controllers)} "
                f"with priority #{self.arbiter.mixture_priority})",
            ))
        for lock in self.arbiter.locks:
            locked = self.arbiter.lock_engaged(lock, now)
            values.append((
                f"lock locks.{lock.name}",
                f" {'locked' if locked else 'free'} (listening to {lock.topic} @ {lock.timeout:f}s "
                f"with priority #{lock.clamped_priority})",
            ))
        values.append(("current priority", lock_priority))
        values.append(("active", self.arbiter.winner(now, fresh) or IDLE))
        values.extend((f"forwarded {name}", count) for name, count in self.forwarded.items())
        values.extend([
            ("rejected_override", self.rejected),
            ("zero_commands", self.zero_commands),
            ("zero_on_lock", self.arbiter.zero_on_lock),
            ("active_changes", self.active_changes),
        ])
        return DiagnosticStatus(
            level=DiagnosticStatus.OK,
            name=f"{self.node.get_name()}: Twist mux status",
            message="ok",
            hardware_id="none",
            values=[KeyValue(key=key, value=str(value)) for key, value in values],
        )
