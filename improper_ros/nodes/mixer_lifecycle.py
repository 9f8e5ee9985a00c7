"""The mixer as a managed (lifecycle) node: `ros2 lifecycle set /mixer configure|activate|...`.

Nav2-style bring-up drives nodes through the lifecycle state machine (rclpy.lifecycle). The mixer
creates its parameters, subscriptions and publishers when it is constructed, as an unmanaged node
would; its lifecycle state decides whether it forwards and learns:

| state                             | forwards                                                      | learns |
|-----------------------------------|---------------------------------------------------------------|--------|
| unconfigured, inactive, finalized | nothing (`inactive_fallback: true`: the twist_mux inputs)     | no     |
| active                            | the winning twist_mux input, or the controller sampled from pi | yes    |

Deactivate keeps theta and the critic in memory, so activate continues from them. Cleanup and
shutdown write the checkpoint (`checkpoint_path`), so the learning survives what comes next.
With `autostart` (the default) the mixer configures and activates itself at start-up, so
`ros2 run improper_ros mixer` behaves as before; `autostart: false` leaves it unconfigured until a
lifecycle manager (or `ros2 lifecycle set`) brings it up.

Not active is implemented as MixerCore.suspended (the learned mixture is held as by a lock: it
forwards nothing, every transition is unlearned, rewards are still consumed so pairing stays in
step) and MixerArbitration.set_suspended (no twist_mux input is forwarded, unless
`inactive_fallback`: a fallback in the twist_mux model is an input below the mixture, so with it
the inputs keep their twist_mux behaviour while only the learning mixer is off).
"""

from __future__ import annotations

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.lifecycle.managed_entity import ManagedEntity
from rclpy.parameter import Parameter

from improper_ros.nodes.parameter_declaration import declare

SUCCESS = TransitionCallbackReturn.SUCCESS


class MixerLifecycle(ManagedEntity):
    """The mixer node's managed entity: gates forwarding and learning by lifecycle state.

    Needs from the node: `core` (MixerCore, None without learned controllers), `arbitration`
    (MixerArbitration), `guard` (mixer_guard.CallbackGuard), `save_checkpoint()` and the
    `checkpoint_path` parameter.
    """

    def __init__(self, node: LifecycleNode) -> None:
        self.node = node
        declare(
            node,
            "autostart",
            True,
            "configure and activate at start-up; false: stay unconfigured until `ros2 lifecycle set`",
            read_only=True,
        )
        declare(
            node,
            "inactive_fallback",
            False,
            "while not active, keep forwarding the twist_mux inputs (topics.*: e.g. a fallback below the "
            "mixture) (true) or forward nothing (false); the learned mixture forwards nothing either way",
        )
        self.state = "unconfigured"
        self._suspend()
        node.add_managed_entity(self)
        node.add_post_set_parameters_callback(node.guard.wrap("lifecycle_parameters", self._on_parameters))

    @property
    def active(self) -> bool:
        return self.state == "active"

    def start(self) -> None:
        """Bring the node up at once when `autostart` is set (the node's last constructor step)."""
        if self.node.get_parameter("autostart").value:
            self.node.trigger_configure()
            self.node.trigger_activate()

    def describe(self) -> str:
        """'' when active, else what the mixer does meanwhile (for /diagnostics)."""
        if self.active:
            return ""
        meanwhile = "only the twist_mux inputs" if self.node.get_parameter("inactive_fallback").value else "nothing"
        return f"lifecycle state {self.state}: forwarding {meanwhile}, learning nothing"

    def _suspend(self) -> None:
        if self.node.core is not None:
            self.node.core.suspended = True
        self.node.arbitration.set_suspended(not self.node.get_parameter("inactive_fallback").value)

    def _on_parameters(self, parameters: list[Parameter]) -> None:
        if not self.active and any(p.name == "inactive_fallback" for p in parameters):
            self._suspend()

    def _checkpoint(self) -> str:
        """Write the checkpoint; what happened, for the log."""
        # rclpy turns a transition's exception into an error transition without a word: count and warn it here
        if self.node.guard.wrap("lifecycle_checkpoint", self.node.save_checkpoint)():
            return f"checkpoint written to {self.node.get_parameter('checkpoint_path').value}"
        if not self.node.get_parameter("checkpoint_path").value:
            return "no checkpoint_path, nothing written"
        return "nothing learned yet, no checkpoint written"

    def _enter(self, state: str, message: str) -> TransitionCallbackReturn:
        self.state = state
        self.node.get_logger().info(f"{state}: {message}")
        return SUCCESS

    # --- transitions (rclpy calls them through LifecycleNode's default on_* callbacks) ----
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._enter("inactive", "configured; activate to forward and learn")

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.node.core is not None:
            self.node.core.suspended = False
        self.node.arbitration.set_suspended(False)
        return self._enter("active", "forwarding and learning")

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._suspend()
        return self._enter("inactive", "stopped forwarding and learning; the learned weights are kept")

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._suspend()
        return self._enter("unconfigured", self._checkpoint())

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._suspend()
        return self._enter("finalized", self._checkpoint())

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._suspend()
        return self._enter("unconfigured", f"recovered from an error in a transition; {self._checkpoint()}")
