"""The mixer: a learned improper multiplexer in front of M base controllers.

Subscribes `state`, `reward`, `controllers/<name>/command` and the `locks`;
each tick it samples a controller from softmax(theta) (over the fresh ones),
forwards that controller's command on `command`, and learns theta online
(ACIL). All maths and safety rules live in improper_ros.core.mixer_core; this
node only converts messages and time.

Clocks: in timer mode ticks, command timeouts and lock timeouts run on the
node's ROS clock, so they honour use_sim_time. In lock-step mode deadlines run
on steady time: with use_sim_time the simulator's clock stops while the loop
waits for a command, so a sim-time deadline would never expire.

Controllers can be added and removed at run time (`controllers` parameter, as
cmd_vel_mux does): subscriptions follow, and the learner keeps the weights of
the controllers that stay (MixerCore.set_controllers).

twist_mux's inputs and locks (`topics.*`, `locks.*`) arbitrate above the
learned mixture, which is one input at `mixture_priority`
(nodes/mixer_arbitration.py); with no controllers the mixer is a twist_mux.

A managed node (mixer_lifecycle): it forwards and learns only while active;
`autostart` (default) activates it at start-up.

Timer mode forwards the chosen controller's messages as they arrive
(`forwarding: on_arrival`, core/mixer_core.py); `mixer/selected`,
`mixer/probabilities` and `mixer/learning` stay one message per decided tick
(what off-policy evaluation reads), and `mixer/forwarded` labels every message
put on `command` with its tick, the index of its tick's decision among the
`mixer/selected` messages, and its controller.

No callback's exception ends the process (nodes/mixer_guard.py): each is
counted in /diagnostics and warned about.

`switch_guard: ope_lower_bound` (off by default) samples from the trusted mixture until a
high-confidence bound says the candidate is better (nodes/mixer_switch_guard.py, core/switch_guard.py),
each look on `mixer/guard` and in /diagnostics; overrides and locks stay above it.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import LifecycleNode
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Bool, Float64, Float64MultiArray, Int32
from std_srvs.srv import Trigger

from improper_ros.core.acil import ACIL
from improper_ros.core.acil_variants import reconfigure
from improper_ros.core.blocks import Blocks
from improper_ros.core.checkpoint import NotOurCheckpoint, save_checkpoint
from improper_ros.core.decision_chain import decision_discount
from improper_ros.core.learners import blocks_config, make_learner, own_settings
from improper_ros.core.mixer_core import Decision, MixerCore
from improper_ros.core.mixture import softmax
from improper_ros.core.time_scale import TimeScale, pick
from improper_ros.nodes.arbitration_parameters import declare_arbitration_parameters
from improper_ros.nodes.blocks_parameters import BLOCKS_LIVE, auto_settings
from improper_ros.nodes.checked_parameters import CheckedParameters
from improper_ros.nodes.checkpoint_restore import read_checkpoint_or_start_fresh, restore_failed
from improper_ros.nodes.command_output import converter, output_type_name, zero_command
from improper_ros.nodes.hot_path import enable_hot_path
from improper_ros.nodes.learner_parameters import ONE_TRAJECTORY, deviations_line
from improper_ros.nodes.message_adapters import (
    InputRejected,
    LabelledArray,
    array_size,
    check_command,
    check_limits,
    check_reward,
    check_state_type,
    discover_type,
    import_message_type,
    labelled_array,
    state_to_array,
    type_name,
)
from improper_ros.nodes.mixer_arbitration import MixerArbitration
from improper_ros.nodes.mixer_checks import twist_stamping
from improper_ros.nodes.mixer_diagnostics import SwitchRate, learning_vector, mixer_status
from improper_ros.nodes.mixer_guard import CallbackGuard
from improper_ros.nodes.mixer_lifecycle import MixerLifecycle
from improper_ros.nodes.mixer_parameters import (
    LEARNER_PARAMETERS,
    declare_mixer_parameters,
    learner_settings,
    limits_of,
    parse_controller_timeouts,
    string_list,
    validate_changes,
)
from improper_ros.nodes.mixer_switch_guard import MixerSwitchGuard
from improper_ros.nodes.node_main import run_node
from improper_ros.nodes.rclpy_private import parameter_overrides
from improper_ros.nodes.saturation_watch import SaturationWatch

# Commands and states: keep-last, reliable, small depth (a late command is worthless).
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
# Rewards pair with transitions (first-in first-out, or by tick window on a timer): none may be dropped.
REWARD_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
# Learning outputs are for plots and bags: reliable.
# Reliable keep-last drops what a lagging reader has not acknowledged once `depth` newer messages
# are out: 10,000 ticks of slack, as the recorder keeps (with 100, a loaded listener in the dwell ROS
# test lost up to 2 % of mixer/probabilities; see publication_counts.RECORDED_QOS for 1,000)
LEARNING_QOS = QoSProfile(depth=10_000, reliability=ReliabilityPolicy.RELIABLE)
# A late subscriber must see the current mixture (as cmd_vel_mux latches `active`).
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
# mixer/forwarded: the tick a forwarded message belongs to, its decision's index among the mixer/selected
# messages (counted from 0 at start-up), and the controller
FORWARDED_LABELS = ("tick", "decision", "controller")
# seconds a newly named controller may take to come up before the log calls it stale
NAMING_GRACE = 5.0
DISCOVERY_PERIOD = 0.5  # seconds between graph look-ups while a type is unknown


class MixerNode(CheckedParameters, LifecycleNode):
    def __init__(self) -> None:
        super().__init__("mixer")
        self.guard = CallbackGuard(self.get_logger())
        # state, answers, reward, done, the tick timer and /clock are served by node_main's lean loop; the rest by
        # the executor
        self.hot_path = enable_hot_path(self)
        declare_mixer_parameters(self)
        arbitration = declare_arbitration_parameters(self)
        try:
            # start-up values (YAML, -p) get the same checks as run-time changes
            current = self._current_parameters()
            validate_changes(current, current)
            self.controllers: list[str] = string_list(self._p("controllers"))
            self.use_stamped, stamping = twist_stamping(self._p("command_type"), self._p("use_stamped"),
                                                        parameter_overrides(self), bool(self.controllers))
        except ValueError as error:
            raise ValueError(f"invalid mixer parameters: {error}") from None
        self.state_size = int(self._p("state_size"))
        self.lockstep = self._p("tick") == "state"
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        learning = bool(self.controllers)
        self.core = None if not learning else MixerCore(
            self.controllers,
            None,
            seed=int(self._p("seed")),
            command_timeout=float(self._p("command_timeout")),
            learning_enabled=bool(self._p("learning_enabled")),
            now=self._now(),
            lockstep=self.lockstep,
            episodic=bool(self._p("done_topic")),
            truncation=bool(self._p("done_topic") and self._p("truncated_topic")),
            controller_timeouts=parse_controller_timeouts(self._p("controller_timeouts")),
            hold_ticks=int(self._p("hold_ticks")),
            discount=float(self._p("discount")),
            reward_aggregation=self._p("reward_aggregation"),
            forwarding=self._p("forwarding"),
        )
        # without learned controllers twist_mux's clock: ROS time (use_sim_time honoured)
        self.arbitration = MixerArbitration(
            self, arbitration, self.core, self._now if learning else self._ros_now,
            int(self._p("mixture_priority")), bool(self._p("zero_on_lock")), callback_group=self.hot_path,
            guard=self.guard.wrap,
        )
        if self.core is not None:
            self.core.gate = self.arbitration.gate
        self.switch_rate = SwitchRate()
        self.saturation = SaturationWatch()
        self.lifecycle = MixerLifecycle(self)
        self.latest_state: np.ndarray | None = None
        self.state_received_at: float | None = None  # steady seconds of the latest valid state
        self.started_at = time.monotonic()
        self.rejected = {"state": 0, "reward": 0, "command": 0}
        self.clamped_commands = 0
        self.first_command_size = 0  # the size of array commands when command_size is 0 (0: none seen yet)
        self.reported_stale: set[str] = set()  # controllers the log has called stale
        self.named_at = dict.fromkeys(self.controllers, time.monotonic())  # steady s a controller was named
        self.last_rejection = ""
        self.saved_at_tick = 0
        self.restored_from: dict | None = self._load_checkpoint()
        # the guarded switch (off by default): its candidate file is checked whole here, before anything runs
        self.switch_guard = (MixerSwitchGuard(self, self._current_parameters(), self.controllers)
                             if learning and self._p("switch_guard") != "none" else None)
        self._cache_tick_parameters()
        self.arbitration.mixture_live = self._answers_states
        # re-filled for every tick instead of rebuilt (layout, list validation): see LabelledArray
        self.probabilities_msg, self.learning_msg, self.selected_msg = LabelledArray(), LabelledArray(), Int32()
        self.forwarded_msg = LabelledArray()

        self.probabilities_pub = self.create_publisher(Float64MultiArray, "mixer/probabilities", LEARNING_QOS)
        self.selected_pub = self.create_publisher(Int32, "mixer/selected", LEARNING_QOS)
        self.learning_pub = self.create_publisher(Float64MultiArray, "mixer/learning", LEARNING_QOS)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.mixture_pub = self.create_publisher(Float64MultiArray, "mixer/mixture", LATCHED_QOS)
        # timer mode: one message per command forwarded (lock-step forwards one per decision: mixer/selected)
        self.forwarded_pub = (None if self.lockstep or not learning
                              else self.create_publisher(Float64MultiArray, "mixer/forwarded", LEARNING_QOS))
        self.command_pub = None
        self.publish_command: Any = None
        self.command_type: type | None = None
        self.command_subscriptions: dict[str, Any] = {}
        self.state_subscribed = False
        guard = self.guard.wrap
        # timer mode: state, reward and done are taken at each tick, in the order they arrived, instead
        # of waking the mixer for each (the tick reads the newest state, and rewards and ends only fill
        # the open tick's window, core/tick_window.py); commands still wake it, to be forwarded on arrival
        self.tick_inputs: list[Any] = []
        if learning:
            self._tick_input(self.create_subscription(Float64, "reward", guard("reward", self._on_reward), REWARD_QOS,
                                                      callback_group=self.hot_path))
        if learning and self._p("done_topic"):
            self._tick_input(self.create_subscription(Bool, self._p("done_topic"), guard("done", self._on_done),
                                                      REWARD_QOS, callback_group=self.hot_path))
            if self._p("truncated_topic"):
                self._tick_input(self.create_subscription(
                    Bool, self._p("truncated_topic"), guard("truncated", self._on_truncated), REWARD_QOS,
                    callback_group=self.hot_path))
        self.create_service(Trigger, "~/save", guard("save", self._on_save, failed_service))
        self.create_service(Trigger, "~/reset", guard("reset", self._on_reset, failed_service))
        self.add_on_set_parameters_callback(guard("validate_parameters", self._validate_parameters, refused_change))
        self.add_post_set_parameters_callback(guard("apply_parameters", self._apply_parameters))
        if not guard("connect", self._connect)():
            self.discovery_timer = self.create_timer(DISCOVERY_PERIOD, guard("connect", self._connect),
                                                     clock=self.steady)
        if learning and self.lockstep:
            # deadlines of command_timeout (>= 0.1 s in practice) checked at 50 Hz, on the hot path so
            # that no timer wakes the executor's thread every 20 ms (see hot_path)
            self.create_timer(0.02, guard("poll", self._poll), clock=self.steady, callback_group=self.hot_path)
        elif learning:
            # /clock drives it; on the hot path with /clock itself (hot_path), beside state, reward and commands
            self.create_timer(1.0 / self._p("rate_hz"), guard("timer", self._on_timer), clock=self.get_clock(),
                              callback_group=self.hot_path)
        self.create_timer(1.0, guard("diagnostics", self._publish_diagnostics), clock=self.steady)
        if learning:
            self.get_logger().info(f"mixing {self.controllers} with {self._algorithm()} ({self._p('tick')} ticks)")
            if self._algorithm() in ("nac", "ac"):
                self.get_logger().info(f"variant {self._p('variant')}: {deviations_line(self._current_parameters())}")
                self.get_logger().info(ONE_TRAJECTORY)
        else:
            self.get_logger().info(f"no learned controllers: {len(arbitration.inputs)} inputs muxed as twist_mux")
        if stamping:
            self.get_logger().info(stamping)
        self.lifecycle.start()

    # --- wiring -------------------------------------------------------------
    def _p(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _graph_type(self, parameter: str, topics: list[str]) -> type | None:
        """The configured message type, or the one the graph advertises on `topics` (None: not yet)."""
        name = self._p(parameter)
        if not name:
            wanted = [self.resolve_topic_name(t) for t in topics]
            try:
                name = discover_type(self.get_topic_names_and_types(), wanted)
            except ValueError as error:
                self.get_logger().error(f"{parameter}: {error}", throttle_duration_sec=5.0)
                return None
            if name is None:
                return None
            try:  # a configured type is checked at start-up, a discovered one here
                discovered = import_message_type(name)
                if parameter == "state_type":
                    check_state_type(discovered)
            except ValueError as error:
                self.get_logger().error(f"{parameter} discovered from the graph: {error}", throttle_duration_sec=5.0)
                return None
            self.get_logger().info(f"{parameter} discovered from the graph: {name}")
            return discovered
        return import_message_type(name)

    def _connect(self) -> bool:
        """Subscribe state and commands once their types are known; True when done."""
        if not self.state_subscribed and self.core is not None:
            state_type = self._graph_type("state_type", ["state"])
            if state_type is not None:
                self._tick_input(self.create_subscription(
                    state_type, "state", self.guard.wrap("state", self._on_state), COMMAND_QOS,
                    callback_group=self.hot_path))
                self.state_subscribed = True
        if self.command_type is None:
            if self.core is None:
                self.command_type = import_message_type(output_type_name("", self.use_stamped, False))
            else:
                self.command_type = self._graph_type("command_type", [self._command_topic(n) for n in self.controllers])
            if self.command_type is not None:
                self._open_output()
                self._sync_command_subscriptions()
        done = (self.state_subscribed or self.core is None) and self.command_type is not None
        if done and getattr(self, "discovery_timer", None) is not None:
            self.discovery_timer.cancel()
        return done

    def _open_output(self) -> None:
        """The `command` publisher (twist_mux's type for twists), and the override inputs of that type."""
        output = import_message_type(
            output_type_name(type_name(self.command_type), self.use_stamped, self.core is not None)
        )
        self.command_pub = publisher = self.create_publisher(output, "command", COMMAND_QOS)
        convert = converter(self.command_type, output, self.get_clock())
        self.publish_command = publisher.publish if convert is None else (lambda msg: publisher.publish(convert(msg)))
        self.arbitration.connect(output, publisher.publish, lambda: zero_command(output, self.get_clock()))

    @staticmethod
    def _command_topic(name: str) -> str:
        return f"controllers/{name}/command"

    def _sync_command_subscriptions(self) -> None:
        if self.command_type is None:
            return  # still discovering: _connect subscribes all controllers then
        for name in set(self.command_subscriptions) - set(self.controllers):
            self.destroy_subscription(self.command_subscriptions.pop(name))
        for name in self.controllers:
            if name not in self.command_subscriptions:
                self.command_subscriptions[name] = self.create_subscription(
                    self.command_type,
                    self._command_topic(name),
                    self.guard.wrap(f"command_{name}", lambda msg, name=name: self._on_command(name, msg)),
                    COMMAND_QOS,
                    callback_group=self.hot_path,
                )

    # --- parameters ---------------------------------------------------------
    def _current_parameters(self) -> dict[str, Any]:
        return {name: parameter.value for name, parameter in self.get_parameters_by_prefix("").items()}

    def _validate_parameters(self, parameters: list) -> SetParametersResult:
        """Reject with a reason; nothing is applied unless the whole configuration stays valid."""
        try:
            validate_changes({p.name: p.value for p in parameters}, self._current_parameters())
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _cache_tick_parameters(self) -> None:
        """Parameters read on every message, as attributes: get_parameter costs about 1 us each."""
        self.state_limits = limits_of(self._p("state_limits"))
        self.command_limits = limits_of(self._p("command_limits"))
        self.reward_limits = limits_of(self._p("reward_limits"))
        self.command_size = int(self._p("command_size"))
        self.state_timeout = float(self._p("state_timeout"))
        self.checkpoint_period = int(self._p("checkpoint_period"))

    def _apply_parameters(self, parameters: list) -> None:
        names = {p.name for p in parameters}
        core = self.core
        self._cache_tick_parameters()
        self.arbitration.set_mixture_priority(int(self._p("mixture_priority")))
        self.arbitration.set_zero_on_lock(bool(self._p("zero_on_lock")))
        if core is None:
            return
        core.chain.discount = float(self._p("discount"))
        core.command_timeout = float(self._p("command_timeout"))
        core.controller_timeouts = parse_controller_timeouts(self._p("controller_timeouts"))
        core.learning_enabled = bool(self._p("learning_enabled"))
        core.set_reward_aggregation(self._p("reward_aggregation"))
        if "controllers" in names and string_list(self._p("controllers")) != self.controllers:
            self._change_controllers(string_list(self._p("controllers")))
        if core.learner is None:
            return
        acil_to_acil = isinstance(core.learner, ACIL) and self._algorithm() in ("nac", "ac")
        if acil_to_acil and names & {*LEARNER_PARAMETERS, "algorithm"}:
            # ac <-> nac and new step sizes or batch sizes: the same learner, critic kept,
            # from its next cycle boundary on
            reconfigure(core.learner, self._algorithm(), self._settings())
        elif isinstance(core.learner, Blocks) and self._algorithm() == "blocks" and names & set(BLOCKS_LIVE):
            # new pair length, perturbation or step size: the same learner, from its next pair on
            core.learner.update_config(blocks_config(own_settings("blocks", self._settings())))
        elif names & {"algorithm", "fixed_probabilities"}:
            # keep the mixture learned so far as the new learner's start
            core.set_learner(self._make_learner(core.state_dim, core.learner.theta.tolist()))
            self._publish_mixture()

    def _change_controllers(self, controllers: list[str]) -> None:
        self.core.set_controllers(controllers)
        self.named_at = {name: self.named_at.get(name, time.monotonic()) for name in controllers}
        self.controllers = controllers
        fixed = self._settings(controllers)["fixed_probabilities"]
        if self._algorithm() == "fixed" and fixed is not None and self.core.learner is not None:
            self.core.learner.resize(np.log(np.maximum(fixed, 1e-300)))  # the configured pi fits the new set
        self._sync_command_subscriptions()
        self.get_logger().info(f"now mixing {controllers}")
        if self.core.learner is not None:
            self._publish_mixture()

    def _publish_mixture(self) -> None:
        """mixer/mixture: the learner's output so far (Learner.output_probabilities)."""
        self.mixture_pub.publish(labelled_array(self.core.learner.output_probabilities(), self.controllers))

    def _settings(self, controllers: list[str] | None = None) -> dict[str, Any]:
        settings = learner_settings(self._current_parameters(), len(controllers or self.controllers))
        # the learner works on the hold_ticks-step decision chain (core/decision_chain.py)
        settings["discount"] = decision_discount(settings["discount"], self._p("hold_ticks"))
        return settings

    def _make_learner(self, state_dim: int, theta: list[float] | None = None, controllers: list[str] | None = None):
        controllers = controllers or self.controllers
        settings = self._settings(controllers)
        if theta is not None:
            settings["theta_init"] = theta
            if settings["fixed_probabilities"] is None or self._algorithm() != "fixed":
                settings["fixed_probabilities"] = softmax(np.asarray(theta)).tolist()
        algorithm = self._algorithm()
        if self._p("algorithm") == "auto":
            settings = auto_settings(settings, self._time_scale())
        # the mixer holds every learner's parameters; the chosen one takes its own
        return make_learner(algorithm, len(controllers), state_dim, own_settings(algorithm, settings))

    def _time_scale(self) -> TimeScale:
        """What `algorithm: auto` picks by: a done_topic makes the task episodic; a timer ticks in seconds
        (a decision lasts hold_ticks of them)."""
        tick = self._p("hold_ticks") / self._p("rate_hz") if self._p("tick") == "timer" else None
        return TimeScale(episodic=bool(self._p("done_topic")), tick_seconds=tick)

    def _algorithm(self) -> str:
        """The learner's algorithm: the parameter's, or for auto the one core.time_scale picks for this mixer."""
        return pick(self._time_scale())[0] if self._p("algorithm") == "auto" else self._p("algorithm")

    # --- inputs -------------------------------------------------------------
    def _now(self) -> float:
        if self.lockstep:
            return time.monotonic()  # what self.steady reads (CLOCK_MONOTONIC), minus a Time object per call
        return self._ros_now()

    def _ros_now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _answers_states(self) -> bool:
        """Whether the mixture can forward: a state came (timer: held since; lock-step: within state_timeout)."""
        received = self.state_received_at
        return received is not None and (not self.lockstep or time.monotonic() - received <= self.state_timeout)

    def _reject(self, kind: str, error: Exception) -> None:
        self.rejected[kind] += 1
        self.last_rejection = f"{kind}: {error}"
        self.get_logger().warn(f"rejected {kind}: {error}", throttle_duration_sec=5.0)

    def _ensure_learner(self, state: np.ndarray) -> None:
        """The learner needs the state size, so it is built on the first valid state."""
        if self.core.learner is not None:
            return
        self.core.state_dim = self.state_size = state.size
        self.core.set_learner(self._make_learner(state.size))
        if self.restored_from is not None:
            path = self._p("checkpoint_path")
            try:
                self.core.restore(self.restored_from, self._algorithm())
                self.saved_at_tick = self.core.counters.ticks
                self.get_logger().info(f"restored learning from {path} at tick {self.core.tick}")
            except ValueError as error:
                # the old file is kept aside: the next save must not destroy another mixer's learning
                restore_failed(path, error, self.get_logger())
        if self.switch_guard is not None:
            self.switch_guard.install(self.core, lambda: self._make_learner(state.size))
        self._publish_mixture()

    def _on_state(self, msg: Any) -> None:
        try:
            state = state_to_array(msg, self.state_size)
            check_limits(state, self.state_limits, "state")
        except InputRejected as error:
            self._reject("state", error)
            return
        try:
            self._ensure_learner(state)
        except ValueError as error:  # a learner this state cannot feed (policy_features names a field beyond it)
            self._reject("state", error)
            return
        self.latest_state = state
        self.state_received_at = time.monotonic()
        if self.lockstep:
            header = getattr(msg, "header", None)
            stamp = (header.stamp.sec, header.stamp.nanosec) if header is not None else None
            self._publish(self.core.on_state(state, self._now(), stamp if stamp != (0, 0) else None))
            self._checkpoint_if_due()

    def _on_command(self, name: str, msg: Any) -> None:
        if name not in self.core.controllers:
            return  # a callback already queued for a controller just removed
        try:
            limits = self.command_limits
            before = repr(msg) if limits else ""
            size = self.command_size or self.first_command_size
            check_command(msg, limits, size)
        except InputRejected as error:
            self._reject("command", error)
            return
        if not size:  # command_size 0: the first valid array command fixes the size for the others
            self.first_command_size = array_size(msg)
        if limits and repr(msg) != before:
            self.clamped_commands += 1
        self._publish(self.core.on_command(name, msg, self._now()))

    def _on_reward(self, msg: Float64) -> None:
        try:
            reward = check_reward(msg.data)
            if len(self.reward_limits) == 2:
                check_limits(np.array([reward]), self.reward_limits, "reward")
        except InputRejected as error:
            self._reject("reward", error)
            self.core.on_rejected_reward()
            return
        self.core.on_reward(reward)

    def _on_done(self, msg: Bool) -> None:
        self.core.on_done(bool(msg.data))

    def _on_truncated(self, msg: Bool) -> None:
        self.core.on_truncated(bool(msg.data))

    def _poll(self) -> None:
        self._publish(self.core.poll(self._now()))

    def _tick_input(self, subscription: Any) -> None:
        """In timer mode, a subscription served at each tick (see __init__); in lock-step, on arrival."""
        if not self.lockstep:
            self.tick_inputs.append(self.hot_path.poll(subscription))

    def _on_timer(self) -> None:
        self.hot_path.take_polled(*self.tick_inputs)
        if self.latest_state is not None and self.command_pub is not None:
            self._publish(self.core.on_timer(self.latest_state, self._now()))
            self._checkpoint_if_due()

    # --- outputs ------------------------------------------------------------
    def _publish(self, decision: Decision | None) -> None:
        """A decision's command (if it has one to send now) and, for a decision rather than an arrival,
        its selection, probabilities and learning state."""
        if decision is None or self.command_pub is None:
            return
        if decision.command is not None:
            self.publish_command(decision.command)
            if self.forwarded_pub is not None:
                self.forwarded_pub.publish(self.forwarded_msg.fill(
                    (decision.tick, self.core.counters.forwarded - 1, decision.controller), FORWARDED_LABELS))
        if decision.arrival:
            return
        self.selected_msg.data = int(decision.controller)
        self.selected_pub.publish(self.selected_msg)
        self.probabilities_pub.publish(self.probabilities_msg.fill(decision.probs_used, self.controllers))
        self.learning_pub.publish(self.learning_msg.fill(*learning_vector(self.core)))

    def _checkpoint_if_due(self) -> None:
        """Every checkpoint_period ticks (counted, not sampled: a silent tick cannot skip a save)."""
        if self.core.counters.ticks - self.saved_at_tick >= self.checkpoint_period:
            self._publish_mixture()
            if not self.save_checkpoint():
                self.saved_at_tick = self.core.counters.ticks  # no file configured: the mixture was still due

    def _report_freshness(self, now: float) -> None:
        """A log line when a controller drops out of the mixture or comes back: /diagnostics alone
        leaves a dead (or misspelt) controller silent in the node's log."""
        core = self.core
        named_before = time.monotonic() - NAMING_GRACE
        stale = {
            name for i, name in enumerate(core.controllers)
            if not core.is_fresh(i, now) and self.named_at.get(name, 0.0) < named_before
        }
        for name in sorted(stale - self.reported_stale):
            index = core.controllers.index(name)
            topic = self.resolve_topic_name(self._command_topic(name))
            self.get_logger().warn(
                f"controller {name}: no command on {topic} within {core.timeout(index):g} s "
                f"(publishers in the graph: {self.count_publishers(topic)}); left out of the mixture until it answers"
            )
        for name in sorted((self.reported_stale - stale) & set(core.controllers)):
            self.get_logger().info(f"controller {name} answers again: back in the mixture")
        self.reported_stale = stale

    def _publish_diagnostics(self) -> None:
        statuses = [self.arbitration.status(self.arbitration.now())]
        if self.core is not None:
            now = self._now()
            self._report_freshness(now)
            saturated = self.saturation.check(self.core, self._algorithm())
            if saturated:
                self.get_logger().warn(saturated)
            extra = {"clamped_command": self.clamped_commands, "algorithm": self._algorithm(),
                     "command_size": self.command_size or self.first_command_size or "any"}
            switch_rate = self.switch_rate.update(self.core.counters.switches, time.monotonic())
            extra["switches_per_second"] = f"{switch_rate:.3f}"
            if self.last_rejection:
                extra["last_rejection"] = self.last_rejection
            if self.command_type is None or not self.state_subscribed:
                extra["discovering"] = "state type" if not self.state_subscribed else "command type"
            if self.lifecycle.describe():
                extra["lifecycle"] = self.lifecycle.describe()
            since = self.state_received_at if self.state_received_at is not None else self.started_at
            extra.update(self.guard.diagnostics())
            if self.switch_guard is not None:
                extra.update(self.switch_guard.diagnostics())
            statuses.insert(0, mixer_status(
                self.core, now, self.rejected, extra, self.get_name(),
                state_silence=time.monotonic() - since, state_timeout=float(self._p("state_timeout")),
            ))
        else:
            if self.lifecycle.describe():
                statuses[0].message = f"{statuses[0].message}; {self.lifecycle.describe()}"
            statuses[0].values.extend(KeyValue(key=k, value=str(v)) for k, v in self.guard.diagnostics().items())
        array = DiagnosticArray(status=statuses)
        array.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(array)

    # --- checkpoints --------------------------------------------------------
    def _load_checkpoint(self) -> dict | None:
        path = self._p("checkpoint_path")
        if not path:
            return None
        controllers = self.controllers if self.core is not None else None
        return read_checkpoint_or_start_fresh(path, controllers, self._algorithm(), self.get_logger())

    def save_checkpoint(self) -> bool:
        path = self._p("checkpoint_path")
        self.save_problem = "no checkpoint_path or nothing learned yet"
        if not path or self.core is None or self.core.learner is None:
            return False
        # the path may change under a running mixer: then it keeps mixing and learning, and writes nothing
        try:
            save_checkpoint(path, {**self.core.checkpoint(self._algorithm()), "saved_at": time.time()})
        except NotOurCheckpoint as error:
            self.save_problem = f"checkpoint {path} not saved: it {error}"
        except OSError as error:
            self.save_problem = f"checkpoint {path} not saved: {error.strerror or error}"
        else:
            self.saved_at_tick = self.core.counters.ticks
            return True
        self.get_logger().error(self.save_problem, throttle_duration_sec=10.0)
        return False

    def _on_save(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success = self.save_checkpoint()
        response.message = "saved" if response.success else self.save_problem
        return response

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if self.core is not None and self.core.learner is not None:
            self.core.set_learner(self._make_learner(self.core.state_dim))
            self.core.assembler.reset()
            self._publish_mixture()
        response.success, response.message = True, "learner reset to theta_init"
        return response


def failed_service(error: Exception, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
    """A guarded service's answer when it raised: failed, saying why."""
    response.success, response.message = False, f"{type(error).__name__}: {error}"
    return response


def refused_change(error: Exception, parameters: list) -> SetParametersResult:
    """A guarded validation's answer when it raised: the change is refused, saying why."""
    return SetParametersResult(successful=False, reason=f"{type(error).__name__}: {error}")


def _save_at_exit(node: MixerNode) -> None:
    node.guard.wrap("save_at_exit", node.save_checkpoint)()


def main(args: list[str] | None = None) -> None:
    run_node(MixerNode, args, before_destroy=_save_at_exit)


if __name__ == "__main__":
    main()
