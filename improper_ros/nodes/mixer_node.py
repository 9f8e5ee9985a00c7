"""The mixer: a learned improper multiplexer in front of M base controllers.

Subscribes `state`, `reward` and `controllers/<name>/command`; each tick it
samples a controller from softmax(theta) (over the fresh ones), forwards that
controller's command on `command`, and learns theta online (ACIL). All maths
lives in improper_ros.core; this node only converts messages and time.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Bool, Float64, Float64MultiArray, Int32
from std_srvs.srv import Trigger

from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.baselines import check_probabilities
from improper_ros.core.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from improper_ros.core.learners import LEARNER_ALGORITHMS, acil_config, make_learner
from improper_ros.core.mixer_core import Decision, MixerCore
from improper_ros.nodes.message_adapters import (
    InputRejected,
    check_command,
    check_reward,
    import_message_type,
    labelled_array,
    state_to_array,
)

# Commands and states: keep-last, reliable, small depth (a late command is worthless).
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
# Rewards pair with transitions first-in first-out: none may be dropped.
REWARD_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
# Learning outputs are for plots and bags: reliable.
LEARNING_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
# A late subscriber must see the current mixture (as cmd_vel_mux latches `active`).
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

LEARNER_PARAMETERS = (
    "variant",
    "actor_step_size",
    "critic_step_size",
    "fisher_regularization",
    "discount",
    "actor_batch",
    "critic_batch",
    "critic_iterations",
    "min_gain",
    "theta_init",
)
POSITIVE = FloatingPointRange(from_value=0.0, to_value=1e6)
# one source of truth for learner defaults: the core's own config
DEFAULTS = ACILConfig()


def _descriptor(description: str, read_only: bool = False, **ranges: Any) -> ParameterDescriptor:
    return ParameterDescriptor(description=description, read_only=read_only, **ranges)


class MixerNode(Node):
    def __init__(self) -> None:
        super().__init__("mixer")
        d = self.declare_parameter
        d(
            "controllers",
            ["serve0", "serve1"],
            _descriptor("Controller names; each publishes on controllers/<name>/command", read_only=True),
        )
        d("algorithm", "nac", _descriptor(f"Learner: one of {', '.join(LEARNER_ALGORITHMS)}"))
        d("variant", "robust", _descriptor("ACIL update: robust (package default) or paper (exactly Alg. 2-3)"))
        d(
            "actor_step_size",
            DEFAULTS.actor_step_size,
            _descriptor("alpha, actor step size", floating_point_range=[POSITIVE]),
        )
        d(
            "critic_step_size",
            DEFAULTS.critic_step_size,
            _descriptor("beta, critic step size", floating_point_range=[POSITIVE]),
        )
        d(
            "fisher_regularization",
            DEFAULTS.fisher_regularization,
            _descriptor("lambda in (F + lambda I)^-1", floating_point_range=[POSITIVE]),
        )
        unit = [FloatingPointRange(from_value=0.0, to_value=0.999)]
        d("discount", DEFAULTS.discount, _descriptor("gamma", floating_point_range=unit))
        batch_range = [IntegerRange(from_value=1, to_value=100000)]
        d("actor_batch", DEFAULTS.actor_batch, _descriptor("B, transitions per actor step", integer_range=batch_range))
        d(
            "critic_batch",
            DEFAULTS.critic_batch,
            _descriptor("H, transitions per critic step", integer_range=batch_range),
        )
        d(
            "critic_iterations",
            DEFAULTS.critic_iterations,
            _descriptor("T_c, critic steps per actor step", integer_range=batch_range),
        )
        d("min_gain", DEFAULTS.min_gain, _descriptor("robust variant: floor of the sign-agreement step gain"))
        d("features", DEFAULTS.features, _descriptor("phi(s): identity, scaled, quadratic or bias", read_only=True))
        d("feature_scale", DEFAULTS.feature_scale, _descriptor("states are divided by this before phi", read_only=True))
        d("theta_init", [0.0], _descriptor("initial theta, one per controller ([0.0] = uniform)"))
        d("learning_enabled", True, _descriptor("false freezes theta (still mixes)"))
        d("fixed_probabilities", [0.0], _descriptor("pi for algorithm=fixed; must sum to 1"))
        seconds = [FloatingPointRange(from_value=0.001, to_value=3600.0)]
        d(
            "command_timeout",
            0.5,
            _descriptor("seconds after which a silent controller is stale", floating_point_range=seconds),
        )
        d("fallback_controller", "", _descriptor("forwarded when no controller is fresh; empty = publish nothing"))
        d("tick", "state", _descriptor("state: one tick per state message (lock-step); timer: rate_hz", read_only=True))
        d(
            "rate_hz",
            50.0,
            _descriptor(
                "tick rate for tick=timer",
                read_only=True,
                floating_point_range=[FloatingPointRange(from_value=0.1, to_value=10000.0)],
            ),
        )
        d("seed", 0, _descriptor("seed of the controller sampling", read_only=True))
        d("checkpoint_path", "", _descriptor("learned state file; empty = no checkpoints", read_only=True))
        d("checkpoint_period", 1000, _descriptor("ticks between checkpoints", integer_range=batch_range))
        d("command_type", "std_msgs/msg/Int32", _descriptor("message type of every command topic", read_only=True))
        d(
            "state_type",
            "sensor_msgs/msg/JointState",
            _descriptor("sensor_msgs/msg/JointState or std_msgs/msg/Float64MultiArray", read_only=True),
        )
        d("state_size", 0, _descriptor("values per state; 0 = take it from the first state", read_only=True))
        d(
            "done_topic",
            "",
            _descriptor("std_msgs/Bool episode-end flag per step (episodic simulators); empty = none", read_only=True),
        )
        d("command_limits", [0.0], _descriptor("[low, high] clamp for numeric commands; [0.0] = none"))

        self.controllers: list[str] = list(self._p("controllers"))
        self.command_type = import_message_type(self._p("command_type"))
        self.state_size = int(self._p("state_size"))
        self.lockstep = self._p("tick") == "state"
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.core = MixerCore(
            self.controllers,
            None,
            seed=int(self._p("seed")),
            command_timeout=float(self._p("command_timeout")),
            fallback_controller=self._p("fallback_controller"),
            learning_enabled=bool(self._p("learning_enabled")),
            now=self._now(),
            lockstep=self.lockstep,
            episodic=bool(self._p("done_topic")),
        )
        self.latest_state: np.ndarray | None = None
        self.rejected = {"state": 0, "reward": 0, "command": 0}
        self.last_rejection = ""
        self.restored_from: dict | None = self._load_checkpoint()

        self.command_pub = self.create_publisher(self.command_type, "command", COMMAND_QOS)
        self.probabilities_pub = self.create_publisher(Float64MultiArray, "mixer/probabilities", LEARNING_QOS)
        self.selected_pub = self.create_publisher(Int32, "mixer/selected", LEARNING_QOS)
        self.learning_pub = self.create_publisher(Float64MultiArray, "mixer/learning", LEARNING_QOS)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.mixture_pub = self.create_publisher(Float64MultiArray, "mixer/mixture", LATCHED_QOS)
        state_type = import_message_type(self._p("state_type"))
        self.create_subscription(state_type, "state", self._on_state, COMMAND_QOS)
        self.create_subscription(Float64, "reward", self._on_reward, REWARD_QOS)
        if self._p("done_topic"):
            self.create_subscription(Bool, self._p("done_topic"), self._on_done, REWARD_QOS)
        for name in self.controllers:
            self.create_subscription(
                self.command_type,
                f"controllers/{name}/command",
                lambda msg, name=name: self._on_command(name, msg),
                COMMAND_QOS,
            )
        self.create_service(Trigger, "~/save", self._on_save)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        if self.lockstep:
            # deadlines run on steady time: with use_sim_time, sim time stops while we wait
            self.create_timer(0.005, self._poll, clock=self.steady)
        else:
            self.create_timer(1.0 / self._p("rate_hz"), self._on_timer)
        self.create_timer(1.0, self._publish_diagnostics, clock=self.steady)
        self.get_logger().info(f"mixing {self.controllers} with {self._p('algorithm')} ({self._p('tick')} ticks)")

    # --- parameters ---------------------------------------------------------
    def _p(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _settings(self, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
        names = (*LEARNER_PARAMETERS, "features", "feature_scale", "fixed_probabilities", "seed")
        settings = {name: self._p(name) for name in names}
        settings.update(overrides or {})
        theta = list(settings.get("theta_init") or [])
        settings["theta_init"] = theta if len(theta) == len(self.controllers) else None
        fixed = list(settings.get("fixed_probabilities") or [])
        settings["fixed_probabilities"] = fixed if len(fixed) == len(self.controllers) else None
        return settings

    def _validate_parameters(self, parameters: list) -> SetParametersResult:
        """Reject with a reason; nothing is applied unless every value is valid."""
        changes = {p.name: p.value for p in parameters}
        merged = self._settings({k: v for k, v in changes.items() if k in (*LEARNER_PARAMETERS, "fixed_probabilities")})
        algorithm = changes.get("algorithm", self._p("algorithm"))
        try:
            if algorithm not in LEARNER_ALGORITHMS:
                raise ValueError(f"unknown algorithm {algorithm!r}; expected one of {', '.join(LEARNER_ALGORITHMS)}")
            if algorithm in ("nac", "ac"):
                acil_config(algorithm, merged).validate()
            elif algorithm == "spge":
                make_learner("spge", len(self.controllers), 1, merged)
            theta = changes.get("theta_init")
            if theta is not None and list(theta) != [0.0] and len(theta) != len(self.controllers):
                raise ValueError(f"theta_init needs {len(self.controllers)} values, got {len(theta)}")
            fixed = changes.get("fixed_probabilities")
            if fixed is not None and list(fixed) != [0.0]:
                check_probabilities(fixed, len(self.controllers))
            if algorithm == "fixed" and "fixed_probabilities" not in changes and "algorithm" in changes:
                current = list(self._p("fixed_probabilities"))
                if current != [0.0]:
                    check_probabilities(current, len(self.controllers))
            fallback = changes.get("fallback_controller")
            if fallback and fallback not in self.controllers:
                raise ValueError(f"fallback_controller {fallback!r} is not one of {self.controllers}")
            limits = changes.get("command_limits")
            if limits is not None and list(limits) != [0.0] and (len(limits) != 2 or limits[0] > limits[1]):
                raise ValueError("command_limits must be [low, high] with low <= high")
            if "command_timeout" in changes and not changes["command_timeout"] > 0:
                raise ValueError("command_timeout must be positive")
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters: list) -> None:
        names = {p.name for p in parameters}
        self.core.command_timeout = float(self._p("command_timeout"))
        self.core.fallback_controller = self._p("fallback_controller")
        self.core.learning_enabled = bool(self._p("learning_enabled"))
        if self.core.learner is None:
            return
        if names & {"algorithm", "fixed_probabilities"}:
            # keep the mixture learned so far as the new learner's start
            theta = np.log(np.maximum(self.core.learner.probabilities(), 1e-12)).tolist()
            self.core.set_learner(self._make_learner(self.core.state_dim, theta))
        elif names & set(LEARNER_PARAMETERS) and isinstance(self.core.learner, ACIL):
            self.core.learner.config = acil_config(self._p("algorithm"), self._settings())

    def _make_learner(self, state_dim: int, theta: list[float] | None = None):
        settings = self._settings({"theta_init": theta} if theta is not None else None)
        return make_learner(self._p("algorithm"), len(self.controllers), state_dim, settings)

    # --- inputs -------------------------------------------------------------
    def _now(self) -> float:
        clock = self.steady if self.lockstep else self.get_clock()
        return clock.now().nanoseconds * 1e-9

    def _reject(self, kind: str, error: Exception) -> None:
        self.rejected[kind] += 1
        self.last_rejection = f"{kind}: {error}"
        self.get_logger().warn(f"rejected {kind}: {error}", throttle_duration_sec=5.0)

    def _ensure_learner(self, state: np.ndarray) -> None:
        """The learner needs the state size, so it is built on the first valid state."""
        if self.core.learner is None:
            self.core.state_dim = self.state_size = state.size
            self.core.set_learner(self._make_learner(state.size))
            if self.restored_from is not None:
                self._restore(self.core, self.restored_from)

    def _on_state(self, msg: Any) -> None:
        try:
            state = state_to_array(msg, self.state_size)
        except InputRejected as error:
            self._reject("state", error)
            return
        self._ensure_learner(state)
        self.latest_state = state
        if self.lockstep:
            header = getattr(msg, "header", None)
            stamp = (header.stamp.sec, header.stamp.nanosec) if header is not None else None
            self._publish(self.core.on_state(state, self._now(), stamp if stamp != (0, 0) else None))

    def _on_command(self, name: str, msg: Any) -> None:
        try:
            limits = list(self._p("command_limits"))
            check_command(msg, limits if len(limits) == 2 else ())
        except InputRejected as error:
            self._reject("command", error)
            return
        self._publish(self.core.on_command(name, msg, self._now()))

    def _on_reward(self, msg: Float64) -> None:
        try:
            reward = check_reward(msg.data)
        except InputRejected as error:
            self._reject("reward", error)
            return
        self.core.on_reward(reward)

    def _on_done(self, msg: Bool) -> None:
        self.core.on_done(bool(msg.data))

    def _poll(self) -> None:
        self._publish(self.core.poll(self._now()))

    def _on_timer(self) -> None:
        if self.latest_state is not None:
            self._publish(self.core.on_timer(self.latest_state, self._now()))

    # --- outputs ------------------------------------------------------------
    def _publish(self, decision: Decision | None) -> None:
        if decision is None:
            return
        self.command_pub.publish(decision.command)
        self.selected_pub.publish(Int32(data=int(decision.controller)))
        self.probabilities_pub.publish(labelled_array(decision.probs_used, self.controllers))
        core = self.core
        learner = core.learner
        theta = getattr(learner, "theta", np.log(np.maximum(learner.probabilities(), 1e-12)))
        w = getattr(learner, "w", np.zeros(0))
        self.learning_pub.publish(
            labelled_array(
                [
                    *theta,
                    getattr(learner, "last_td_scale", 0.0),
                    float(np.linalg.norm(w)),
                    getattr(learner, "steps", 0),
                ],
                [*(f"theta_{n}" for n in self.controllers), "td_error_scale", "critic_norm", "steps"],
            )
        )
        if core.counters.ticks % int(self._p("checkpoint_period")) == 0:
            self.mixture_pub.publish(labelled_array(learner.probabilities(), self.controllers))
            self.save_checkpoint()

    def _publish_diagnostics(self) -> None:
        status = DiagnosticStatus(name="improper_ros: mixer", hardware_id=self.get_name())
        values = {f"rejected_{k}": v for k, v in self.rejected.items()}
        if self.core.learner is not None:
            now = self._now()
            c = self.core.counters
            values.update(
                ticks=c.ticks,
                forwarded=c.forwarded,
                fallbacks=c.fallbacks,
                silent_ticks=c.silent_ticks,
                transitions=c.transitions,
            )
            for i, name in enumerate(self.controllers):
                values[f"fresh_{name}"] = self.core.is_fresh(i, now)
            learner = self.core.learner
            values["probabilities"] = ",".join(f"{p:.4f}" for p in learner.probabilities())
            values["critic_norm"] = float(np.linalg.norm(getattr(learner, "w", np.zeros(0))))
            values["td_error_scale"] = getattr(learner, "last_td_scale", 0.0)
            values["critic_resets"] = getattr(learner, "critic_resets", 0)
            stale = [n for i, n in enumerate(self.controllers) if not self.core.is_fresh(i, now)]
            status.level = DiagnosticStatus.WARN if stale else DiagnosticStatus.OK
            status.message = f"stale: {', '.join(stale)}" if stale else "all controllers fresh"
        else:
            status.level, status.message = DiagnosticStatus.WARN, "waiting for the first valid state"
        if self.last_rejection:
            values["last_rejection"] = self.last_rejection
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(array)

    # --- checkpoints --------------------------------------------------------
    def _load_checkpoint(self) -> dict | None:
        path = self._p("checkpoint_path")
        if not path:
            return None
        try:
            payload = load_checkpoint(path)
        except CheckpointError as error:
            self.get_logger().error(f"{error}; starting from scratch and keeping the file aside")
            return None
        if payload is not None and payload.get("controllers") != self.controllers:
            self.get_logger().error(
                f"checkpoint {path} is for controllers {payload.get('controllers')}, not {self.controllers}; ignored"
            )
            return None
        return payload

    def _restore(self, core: MixerCore, payload: dict) -> None:
        try:
            if payload.get("algorithm") == self._p("algorithm"):
                core.learner.load_state_dict(payload["learner"])
            core.restore_rng(payload["rng"])
            core.tick, core.counters.ticks = payload["tick"], payload["ticks"]
            self.get_logger().info(f"restored learning from {self._p('checkpoint_path')} at tick {core.tick}")
        except (KeyError, TypeError, ValueError) as error:
            self.get_logger().error(f"checkpoint does not fit this mixer ({error}); starting from scratch")

    def save_checkpoint(self) -> bool:
        path = self._p("checkpoint_path")
        if not path or self.core.learner is None:
            return False
        save_checkpoint(
            path,
            {
                "controllers": self.controllers,
                "algorithm": self._p("algorithm"),
                "learner": self.core.learner.state_dict(),
                "rng": self.core.rng_state(),
                "tick": self.core.tick,
                "ticks": self.core.counters.ticks,
                "saved_at": time.time(),
            },
        )
        return True

    def _on_save(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success = self.save_checkpoint()
        response.message = "saved" if response.success else "no checkpoint_path or nothing learned yet"
        return response

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if self.core.learner is not None:
            self.core.set_learner(self._make_learner(self.core.state_dim))
            self.core.assembler.reset()
        response.success, response.message = True, "learner reset to theta_init"
        return response


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = MixerNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.save_checkpoint()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
