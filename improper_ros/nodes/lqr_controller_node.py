"""lqr_controller: a base controller u = -K x as a ROS node.

Subscribes `state` (sensor_msgs/JointState with joints 'x' and 'theta') and
publishes one `controllers/<controller_name>/command` (std_msgs/Float64) per
state. A state re-sent with the stamp of the previous one is not answered
again (the mixer numbers each controller's answers by state, so a second
answer would shift them all by one); unstamped states are always answered.
The gain K is the `gain` parameter when it has 4 entries; otherwise it
is designed by DARE on the linearised model of the `cart_mass`, `pole_mass`,
`pole_half_length`, `pole_inertia`, `gravity`, `dt` parameters with cost
`q_diag`, `r`, and perturbed as K_opt + perturbation_sign * Delta with one
seeded draw (`seed`): `perturbation: absolute` is the paper's
Delta_i = perturbation_scale N(0, 1) (scale = the std), `relative` is
Delta_i = perturbation_scale |K_i| N(0, 1). Gain parameters can be changed at
run time; invalid values are rejected with a reason.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from improper_ros.nodes.checked_parameters import CheckedParameters
from improper_ros.nodes.hot_path import enable_hot_path
from improper_ros.nodes.node_main import run_node
from improper_ros.nodes.parameter_declaration import TOPIC_TOKEN, declare, topic_token
from improper_ros.nodes.publication_counts import RECORDED_QOS
from improper_ros.policies.lqr import (
    CartpoleModel,
    LQRController,
    linearised_model,
    lqr_gain,
    perturb_gain,
)

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
GAIN_PARAMETERS = (
    "gain",
    "cart_mass",
    "pole_mass",
    "pole_half_length",
    "pole_inertia",
    "gravity",
    "dt",
    "q_diag",
    "r",
    "perturbation",
    "perturbation_scale",
    "perturbation_sign",
    "seed",
    "force_limit",
)


def _positive(high: float) -> list[FloatingPointRange]:
    return [FloatingPointRange(from_value=0.0, to_value=high, step=0.0)]


class LqrControllerNode(CheckedParameters, Node):
    def __init__(self) -> None:
        super().__init__("lqr_controller")
        declare = self._declare
        declare("controller_name", "lqr", "publishes controllers/<name>/command", read_only=True, check=topic_token,
                constraints=TOPIC_TOKEN)
        declare("gain", [0.0], "K for u = -K [x, x_dot, theta, theta_dot]; not 4 entries: DARE")
        declare("cart_mass", 1.0, "m_k (kg)", _positive(1e3))
        declare("pole_mass", 0.1, "m_p (kg)", _positive(1e3))
        declare("pole_half_length", 0.5, "l (m), half the pole's length", _positive(100.0))
        declare("pole_inertia", 0.0, "pole inertia about its centre; 0: uniform rod", _positive(1e3))
        declare("gravity", 9.81, "g (m/s^2)", _positive(100.0))
        declare("dt", 0.02, "control period of the discretised model (s)", _positive(1.0))
        declare("q_diag", [1.0, 1.0, 10.0, 1.0], "diagonal of Q of the LQR cost")
        declare("r", 0.1, "R of the LQR cost", _positive(1e6))
        # relative by default: configs written before `perturbation` existed keep their gains
        declare("perturbation", "relative", "form of Delta: absolute (s N(0, 1)) or relative (s |K_i| N(0, 1))")
        declare("perturbation_scale", 0.0, "s of Delta: its std when absolute, of |K_i| N(0, 1) when relative",
                _positive(100.0))
        declare(
            "perturbation_sign",
            1,
            "+1: K_opt + Delta, -1: K_opt - Delta",
            integer_range=[IntegerRange(from_value=-1, to_value=1, step=2)],
        )
        declare("seed", 0, "seed of Delta", integer_range=[IntegerRange(from_value=0, to_value=2**31 - 1, step=1)])
        declare("force_limit", 0.0, "clip |u| to this (N); 0 means no limit", _positive(1e6))

        try:
            self.controller = self._design({})
        except np.linalg.LinAlgError as error:
            raise ValueError(f"{self.get_name()}: no LQR gain for these model and cost parameters ({error})") from None
        self.add_on_set_parameters_callback(self._on_set_parameters)
        name = self.get_parameter("controller_name").value
        self.command_pub = self.create_publisher(Float64, f"controllers/{name}/command", RECORDED_QOS)
        # answered on node_main's lean loop (see hot_path); gain changes run under the same lock
        self.create_subscription(JointState, "state", self._on_state, RELIABLE, callback_group=enable_hot_path(self))
        self.last_stamp: tuple[int, int] | None = None
        self.answered = 0
        self.get_logger().info(f"K = {np.array2string(self.controller.gain, precision=4)}")

    def _declare(self, name: str, default: Any, description: str, *ranges: Any, **options: Any) -> None:
        declare(self, name, default, description, *ranges, **options)

    def _design(self, overrides: dict[str, Any]) -> LQRController:
        """The controller from the current parameters with `overrides` applied."""

        def value(name: str) -> Any:
            return overrides[name] if name in overrides else self.get_parameter(name).value

        force_limit = float(value("force_limit"))
        limit = force_limit if force_limit > 0.0 else None
        gain = np.asarray(value("gain"), dtype=float)
        if gain.size == 4:
            return LQRController(gain, limit)
        inertia = float(value("pole_inertia"))
        model = CartpoleModel(
            cart_mass=float(value("cart_mass")),
            pole_mass=float(value("pole_mass")),
            pole_half_length=float(value("pole_half_length")),
            gravity=float(value("gravity")),
            pole_inertia=inertia if inertia > 0.0 else None,
        )
        q_diag = np.asarray(value("q_diag"), dtype=float)
        if q_diag.shape != (4,) or np.any(q_diag < 0.0):
            raise ValueError(f"q_diag needs 4 non-negative entries, got {q_diag.tolist()}")
        optimal = lqr_gain(linearised_model(model, float(value("dt"))), np.diag(q_diag), float(value("r")))
        gain = perturb_gain(  # ValueError naming perturbation for an unknown kind
            optimal, str(value("perturbation")), float(value("perturbation_scale")), int(value("perturbation_sign")),
            int(value("seed")),
        )
        return LQRController(gain, limit)

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        changes = {p.name: p.value for p in parameters if p.name in GAIN_PARAMETERS}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            controller = self._design(changes)
        except (ValueError, np.linalg.LinAlgError) as error:
            return SetParametersResult(successful=False, reason=str(error))
        if not np.all(np.isfinite(controller.gain)):
            return SetParametersResult(successful=False, reason="the gain is not finite")
        # validation and design succeeded together, so applying cannot fail
        self.controller = controller
        self.get_logger().info(f"K = {np.array2string(controller.gain, precision=4)}")
        return SetParametersResult(successful=True)

    def _on_state(self, msg: JointState) -> None:
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if stamp == self.last_stamp and stamp != (0, 0):
            return
        self.last_stamp = stamp
        try:
            x, theta = msg.name.index("x"), msg.name.index("theta")
            state = np.array([msg.position[x], msg.velocity[x], msg.position[theta], msg.velocity[theta]])
        except (ValueError, IndexError):
            self.get_logger().warning("state lacks joints 'x' and 'theta' with velocities", throttle_duration_sec=5.0)
            return
        if not np.all(np.isfinite(state)):
            return
        self.command_pub.publish(Float64(data=self.controller(state)))
        self.answered += 1


def main(args: list[str] | None = None) -> None:
    run_node(LqrControllerNode, args)


if __name__ == "__main__":
    main()
