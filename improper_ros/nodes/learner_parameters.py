"""The mixer's learner parameters: declared with the chosen variant's values as defaults.

`variant` (read-only) is declared first; every ACIL field is then declared with the value that
variant gives it (core.acil_variants), so `-p variant:=paper` yields exactly the paper's values
for every parameter the user did not set, through the parameter services, `ros2 param get` and
`ros2 param dump` alike; a parameter the user did set overrides just that field. `robust_addons`
names the add-ons on top of the variant (`[""]` = none; default: the variant's own).

Not declared: `restart`. Alg. 2's actor samples s' ~ P_bar, which restarts the system to rho with
probability 1 - gamma; a mixer cannot reset the robot or simulator it runs beside, so it always
learns from the one trajectory it sees (restart: none, the reading of Sec. 4's "without forced
resets"), and its start-up log names it among the fields that differ, with variant paper too.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from improper_ros.core.acil import CRITIC_INITS, OUTPUT_ITERATES
from improper_ros.core.acil_addons import ADDON_NAMES
from improper_ros.core.acil_variants import VARIANTS, paper_deviations, variant_values
from improper_ros.core.features import FEATURE_KINDS
from improper_ros.core.policy_features import POLICY_FEATURE_KINDS

# descriptor ranges, shared with mixer_parameters
POSITIVE = [FloatingPointRange(from_value=0.0, to_value=1e6)]
COUNT = [IntegerRange(from_value=1, to_value=100000)]
UNIT_OPEN = [FloatingPointRange(from_value=0.0, to_value=0.999)]
# (0, 1]: the descriptor holds [0, 1], the validation refuses the 0
FRACTION = [FloatingPointRange(from_value=0.0, to_value=1.0)]

# name -> (description, read_only, descriptor ranges)
_FIELDS: dict[str, tuple[str, bool, dict[str, Any]]] = {
    "actor_step_size": ("alpha, actor step size", False, {"floating_point_range": POSITIVE}),
    "critic_step_size": ("beta, critic step size", False, {"floating_point_range": POSITIVE}),
    "fisher_regularization": ("lambda in (F + lambda I)^-1 (nac)", False, {"floating_point_range": POSITIVE}),
    "discount": ("gamma", False, {"floating_point_range": UNIT_OPEN}),
    "actor_batch": ("B, transitions per actor step", False, {"integer_range": COUNT}),
    "critic_batch": ("H, transitions per critic step", False, {"integer_range": COUNT}),
    "critic_iterations": ("T_c, critic steps per actor step", False, {"integer_range": COUNT}),
    "critic_init": (f"w_0 of every cycle: {' or '.join(CRITIC_INITS)} (paper: zero)", False, {}),
    "output_iterate": (f"what mixer/mixture reports: {' or '.join(OUTPUT_ITERATES)} iterate (paper: uniform)",
                       False, {}),
    "features": (f"phi(s): {', '.join(FEATURE_KINDS)} (paper: buffer_scaled)", True, {}),
    "feature_scale": ("states are divided by this before phi (buffer_scaled: the queue buffer)", True,
                      {"floating_point_range": [FloatingPointRange(from_value=1e-9, to_value=1e9)]}),
    "policy_features": (f"f(s) of the contextual mixture softmax(Theta f(s)): {', '.join(POLICY_FEATURE_KINDS)} "
                        "(none: the paper's stationary mixture; nac and ac only)", True, {}),
    "policy_feature_scale": ("states are divided by this before f (it sets what Theta means: fixed for a run)", True,
                             {"floating_point_range": [FloatingPointRange(from_value=1e-9, to_value=1e9)]}),
    "min_gain": ("kesten add-on: floor of the sign-agreement step gain, (0, 1]", False,
                 {"floating_point_range": FRACTION}),
    "trust_region_radius": ("trust_region add-on: most any theta coordinate moves per actor step", False,
                            {"floating_point_range": POSITIVE}),
}
# changeable at run time (at the learner's next cycle boundary)
LIVE_FIELDS = tuple(name for name, (_, read_only, _) in _FIELDS.items() if not read_only)


def declare_learner_parameters(node: Node) -> None:
    """variant and robust_addons first; then every field with the variant's value as its default."""
    variant = node.declare_parameter(
        "variant", "robust",
        ParameterDescriptor(description=f"ACIL variant: {' or '.join(VARIANTS)} (exactly Alg. 2-3); the default "
                            "of every learner parameter", read_only=True)).value
    known = variant if variant in VARIANTS else "robust"  # a bad value is reported by the validation
    defaults = variant_values(known)
    addons = node.declare_parameter(
        "robust_addons", list(defaults["robust_addons"]) or [""],
        ParameterDescriptor(description=f"add-ons on top of the variant, some of {', '.join(ADDON_NAMES)}; "
                            '[""] = none', read_only=True)).value
    names = [a for a in addons if a]
    if set(names) <= set(ADDON_NAMES):
        defaults = variant_values(known, names)
    for name, (description, read_only, ranges) in _FIELDS.items():
        node.declare_parameter(name, defaults[name],
                               ParameterDescriptor(description=description, read_only=read_only, **ranges))


def acil_settings(values: Mapping[str, Any]) -> dict[str, Any]:
    """The learner factory's ACIL settings from parameter values (the node always runs restart: none)."""
    settings = {name: values.get(name) for name in _FIELDS}
    settings["variant"] = values.get("variant")
    settings["robust_addons"] = [a for a in values.get("robust_addons") or [] if a]
    settings["restart"] = "none"
    return settings


def deviations_line(values: Mapping[str, Any]) -> str:
    """One log line: every way the learner the node runs differs from the paper's ACIL, the node's own
    restart: none included (so variant paper says which reading of Alg. 2 it runs, not "exactly")."""
    differs = paper_deviations(acil_settings(values))

    def show(name: str, value: Any) -> Any:
        return list(value) if name == "robust_addons" else value

    shown = [f"{name} {show(name, value)} (paper: {show(name, paper)})" for name, (value, paper) in differs.items()]
    return "differs from the paper's ACIL in: " + "; ".join(shown)


ONE_TRAJECTORY = ("learning from one trajectory, no restarts to rho (Alg. 2's P_bar): a mixer cannot reset "
                  "the system it runs beside")
