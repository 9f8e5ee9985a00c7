"""The guarded switch's parameters (core/switch_guard.py): declarations and their checks.

Off by default (`switch_guard: none`). With `ope_lower_bound` the mixer samples from `guard_trusted`
until the candidate (`guard_candidate`: a checkpoint file, e.g. from `improper-ros learn`; empty =
the mixer's own learner) is better with confidence `guard_confidence`; all are read-only (a look's
confidence is spent from the start of the run). The bound needs the reward's range: `reward_limits`
(the mixer rejects rewards outside it, so every reward the guard sees lies inside). One decision per
tick (hold_ticks 1) and a fixed controller list: a dwell or a new controller would change what the
logged probabilities mean.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from improper_ros.core.baselines import check_probabilities
from improper_ros.core.switch_guard import GUARD_BOUNDS, SWITCH_GUARDS, GuardSettings
from improper_ros.nodes.mixer_checks import ParameterProblem

TICK_COUNT = [IntegerRange(from_value=1, to_value=100_000_000)]


def declare_guard_parameters(node: Node) -> None:
    d = node.declare_parameter
    d("switch_guard", "none", ParameterDescriptor(
        description="none: the mixture is the learner's; ope_lower_bound: the trusted mixture (guard_trusted) until "
                    "a high-confidence lower bound on the candidate's value (guard_candidate) beats it, each look "
                    "on mixer/guard", read_only=True, additional_constraints=f"one of {', '.join(SWITCH_GUARDS)}"))
    d("guard_confidence", 0.95, ParameterDescriptor(
        description="1 - delta: the chance that the guard ever switches to a truly worse candidate is at most delta "
                    "(look k spends delta / (k (k + 1)))", read_only=True,
        floating_point_range=[FloatingPointRange(from_value=0.5, to_value=0.999999)]))
    d("guard_window", 5000, ParameterDescriptor(
        description="ticks: a look uses the trusted mixture's segments of the latest guard_window ticks",
        read_only=True, integer_range=TICK_COUNT))
    d("guard_period", 500, ParameterDescriptor(
        description="ticks of the trusted mixture between two looks", read_only=True, integer_range=TICK_COUNT))
    d("guard_segment", 50, ParameterDescriptor(
        description="L, ticks per segment (treated as independent: long against the time the system forgets "
                    "its state)", read_only=True, integer_range=TICK_COUNT))
    d("guard_bound", "empirical_bernstein", ParameterDescriptor(
        description="empirical_bernstein: HCOPE's concentration bound (segments independent, rewards in "
                    "reward_limits); student_t: approximate HCPI (also assumes the mean normal, far tighter)",
        read_only=True, additional_constraints=f"one of {', '.join(GUARD_BOUNDS)}"))
    d("guard_candidate", "", ParameterDescriptor(
        description="checkpoint file of the candidate (same controllers and algorithm; loaded as the mixer's "
                    "learner at the switch); empty = the mixer's own learner's current mixture", read_only=True))
    d("guard_trusted", [0.0], ParameterDescriptor(
        description="the trusted mixture, one probability per controller ([0.0] = uniform); off-policy evaluation "
                    "needs it to give every controller the candidate uses some probability", read_only=True))


def trusted_mixture(values: Mapping[str, Any], num_controllers: int) -> list[float]:
    """guard_trusted, or uniform for [0.0]."""
    trusted = list(values["guard_trusted"] or [])
    if trusted in ([], [0.0]):
        return [1.0 / num_controllers] * num_controllers
    return trusted


def guard_settings(values: Mapping[str, Any]) -> GuardSettings:
    low, high = (list(values["reward_limits"]) + [0.0, 0.0])[:2]
    return GuardSettings(confidence=float(values["guard_confidence"]), window=int(values["guard_window"]),
                         period=int(values["guard_period"]), segment=int(values["guard_segment"]),
                         bound=values["guard_bound"], reward_low=float(low), reward_high=float(high))


def check_guard(merged: Mapping[str, Any], controllers: list[str], controllers_changed: bool) -> None:
    """ParameterProblem naming the parameter when the guard's configuration cannot work."""
    guard = merged["switch_guard"]
    if guard not in SWITCH_GUARDS:
        raise ParameterProblem("switch_guard", guard, "unknown", f"one of {', '.join(SWITCH_GUARDS)}")
    if guard == "none":
        return
    if not controllers:
        raise ParameterProblem("switch_guard", guard, "no controllers: nothing to guard", "none")
    if controllers_changed:
        raise ValueError("controllers cannot change while switch_guard is on: the trusted mixture and the logged "
                         "probabilities are for the controllers the mixer started with; restart to change them")
    limits = list(merged["reward_limits"] or [])
    if len(limits) != 2 or not limits[0] < limits[1]:
        raise ParameterProblem("reward_limits", limits, "switch_guard ope_lower_bound needs the reward's range",
                               "[low, high] with low < high")
    if int(merged["hold_ticks"]) != 1:
        raise ParameterProblem("hold_ticks", merged["hold_ticks"], "switch_guard needs one decision per tick", "1")
    if merged["guard_bound"] not in GUARD_BOUNDS:
        raise ParameterProblem("guard_bound", merged["guard_bound"], "unknown", f"one of {', '.join(GUARD_BOUNDS)}")
    if int(merged["guard_window"]) < 2 * int(merged["guard_segment"]):
        raise ParameterProblem("guard_window", merged["guard_window"], "a look needs two segments",
                               f"at least 2 x guard_segment = {2 * int(merged['guard_segment'])}")
    trusted = trusted_mixture(merged, len(controllers))
    try:
        check_probabilities(trusted, len(controllers))
    except ValueError as error:
        raise ParameterProblem("guard_trusted", merged["guard_trusted"], str(error),
                               f"{len(controllers)} non-negative numbers summing to 1; [0.0] = uniform") from None
