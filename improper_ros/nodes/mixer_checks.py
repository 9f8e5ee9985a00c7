"""Mixer parameter checks that no descriptor can make: message types (and a twist type against
use_stamped), per-controller lists without controllers, and the rows one ACIL cycle may hold.

Each raises ParameterProblem, a ValueError whose text names the parameter, its value, what is wrong
and what is allowed; mixer_parameters.validate_changes calls them at start-up (exit 2, one line)
and for every live change (the change is refused with that reason).
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from typing import Any

from improper_ros.core.acil_variants import resolve
from improper_ros.core.baselines import check_probabilities
from improper_ros.nodes.checked_parameters import format_value
from improper_ros.nodes.command_output import TWIST, TWIST_STAMPED
from improper_ros.nodes.message_adapters import STATE_TYPES_IN_WORDS, check_state_type, import_message_type

PER_CONTROLLER = ("theta_init", "fixed_probabilities")
CYCLE_FIELDS = ("critic_batch", "critic_iterations", "actor_batch")


class ParameterProblem(ValueError):
    """A value the mixer cannot use; str() is the whole reason."""

    def __init__(self, name: str, value: Any, problem: str, allowed: str) -> None:
        super().__init__(f"{name} = {format_value(value)} is not allowed ({problem}); allowed: {allowed}")


def check_message_types(changes: Mapping[str, Any]) -> None:
    """command_type and state_type name ROS message classes; the state type is one the mixer can read.
    Empty: discovered from the graph (and checked then)."""
    for name in ("command_type", "state_type"):
        value = changes.get(name)
        if not value:
            continue
        allowed = "a ROS message type package/msg/Type, or '' to discover it from the graph"
        if name == "state_type":
            allowed = f"{STATE_TYPES_IN_WORDS}, or '' to discover it from the graph"
        try:
            cls = import_message_type(value)
            if name == "state_type":
                check_state_type(cls)
        except ValueError as error:
            raise ParameterProblem(name, value, str(error).split(";")[0], allowed) from None


def check_without_controllers(set_lists: Mapping[str, Sequence[float]]) -> None:
    """With no controllers there is nothing to weigh: theta_init and fixed_probabilities (those of
    PER_CONTROLLER set, i.e. not [0.0]) must stay unset."""
    for name, value in set_lists.items():
        problem = "no controllers: nothing to weigh"
        if name == "fixed_probabilities":
            try:
                check_probabilities(value, len(value))
            except ValueError as error:
                problem = str(error)
        raise ParameterProblem(name, value, problem, "one value per controller; [0.0] = unset")


def cycle_rows(settings: Mapping[str, Any]) -> tuple[int, bool]:
    """Transitions one ACIL cycle keeps in memory at most, and whether whole_cycle is on: a batch (H
    or B) at a time, or, with the whole_cycle add-on, the critic phase's T_c * H rows too, kept for
    the actor step."""
    values = resolve(settings)
    critic, iterations, actor = (int(values[name]) for name in CYCLE_FIELDS)
    if "whole_cycle" in values["robust_addons"]:
        return critic * iterations + actor, True
    return max(critic, actor), False


def check_cycle_rows(settings: Mapping[str, Any], limit: int, changed: Sequence[str]) -> None:
    """At most `limit` (max_cycle_rows) rows per cycle; the error names the parameter just changed."""
    rows, whole_cycle = cycle_rows(settings)
    if rows <= limit:
        return
    how = ("critic_batch * critic_iterations + actor_batch: whole_cycle keeps the critic's rows" if whole_cycle
           else "the larger of critic_batch and actor_batch")
    name = next((n for n in (*CYCLE_FIELDS, "robust_addons") if n in changed), "max_cycle_rows")
    value = settings.get(name) if name != "max_cycle_rows" else limit
    raise ParameterProblem(
        name, value, f"a cycle would hold {rows} transitions ({how}), more than max_cycle_rows = {limit}",
        "batch sizes whose cycle holds at most max_cycle_rows transitions (raise max_cycle_rows to allow more)",
    )


def twist_stamping(command_type: str, use_stamped: bool, given: Collection[str], learning: bool) -> tuple[bool, str]:
    """use_stamped as the mixer applies it, and the INFO line saying why, when a twist command_type
    decides it ('' when nothing needs saying).

    A twist command_type set by the user wins over use_stamped's default (true, twist_mux's): a
    twist_mux user's Twist publishers would otherwise never match a TwistStamped subscription, and
    nothing would say why. Both set and different: the controllers' twists are converted, as the
    README promises; with no controllers there is nothing to convert, so that is refused. Without
    controllers a command_type that is no twist is refused too: a twist_mux forwards twists only.
    """
    if "command_type" not in given or not command_type:
        return use_stamped, ""
    if command_type not in (TWIST, TWIST_STAMPED):
        if learning:
            return use_stamped, ""
        raise ParameterProblem("command_type", command_type, "no controllers: the mixer is a twist_mux of twists",
                               f"{TWIST} or {TWIST_STAMPED} (as use_stamped), or unset")
    stamped = command_type == TWIST_STAMPED
    if stamped == use_stamped:
        return use_stamped, ""
    output = TWIST_STAMPED if use_stamped else TWIST
    if "use_stamped" in given:
        if not learning:
            raise ParameterProblem(
                "use_stamped", use_stamped, f"command_type is {command_type}, and with no controllers nothing is "
                "converted", f"use_stamped: {format_value(stamped)} with this command_type, or only one of the two set")
        shown = format_value(use_stamped)
        return use_stamped, f"controllers' {command_type} commands go out as {output} (use_stamped: {shown})"
    return stamped, (f"command and the topics.* inputs carry {command_type}, as command_type says (use_stamped, "
                     f"not set, would make them {output}; set it to convert)")
