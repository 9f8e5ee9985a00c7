"""The mixer's ROS parameters: declarations with descriptors, and validation of changes.

Read-only parameters need a restart (rclpy refuses to change them); all others
can be set at run time and are validated here as a whole configuration (the
current values with the change applied), so a change that would leave the
mixer inconsistent is rejected with a reason and nothing is applied.

Conventions for "unset" list values, because a ROS parameter array cannot be
declared empty with a type: `[0.0]` for double arrays (theta_init,
fixed_probabilities, *_limits) and `[""]` for string arrays (controllers,
controller_timeouts); an empty list is accepted as unset too. No controllers
means no learning: the mixer is then a twist_mux (nodes/mixer_arbitration.py
declares twist_mux's `topics.*`, `locks.*` and the arbitration parameters).

Per-controller timeouts: `controller_timeouts` is a list of "name:seconds"
entries (e.g. ["slow_planner:2.0"]); a controller without an entry uses
`command_timeout`. Keyed by name rather than aligned by index, so adding or
removing controllers at run time cannot silently shift timeouts onto the
wrong controller; an entry for a removed controller simply stops applying.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from improper_ros.core.acil_variants import VARIANTS, acil_config, resolve
from improper_ros.core.baselines import check_probabilities
from improper_ros.core.features import make_features
from improper_ros.core.learners import LEARNER_ALGORITHMS, make_learner, own_settings, refuse_contextual
from improper_ros.core.mixer_core import FORWARDING, check_forwarding
from improper_ros.core.policy_features import check_policy_features, make_policy_features
from improper_ros.core.tick_window import REWARD_AGGREGATIONS, check_aggregation
from improper_ros.core.time_scale import TimeScale, pick
from improper_ros.nodes.blocks_parameters import BLOCKS_LIVE, auto_settings, blocks_settings, declare_blocks_parameters
from improper_ros.nodes.guard_parameters import check_guard, declare_guard_parameters
from improper_ros.nodes.halving_parameters import declare_halving_parameters, halving_settings
from improper_ros.nodes.learner_parameters import (
    COUNT,
    FRACTION,
    LIVE_FIELDS,
    POSITIVE,
    acil_settings,
    declare_learner_parameters,
)
from improper_ros.nodes.mixer_checks import (
    PER_CONTROLLER,
    ParameterProblem,
    check_cycle_rows,
    check_message_types,
    check_without_controllers,
)

# learner parameters changeable at run time (ACIL's at its next cycle boundary)
LEARNER_PARAMETERS = (*LIVE_FIELDS, "theta_init", "exp3_learning_rate", "exp3_exploration", *BLOCKS_LIVE)
SECONDS = [FloatingPointRange(from_value=0.001, to_value=3600.0)]
TICKS = ("state", "timer")
# a name that can be one token of a ROS topic name (controllers/<name>/command)
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def _descriptor(description: str, read_only: bool = False, **ranges: Any) -> ParameterDescriptor:
    return ParameterDescriptor(description=description, read_only=read_only, **ranges)


def declare_mixer_parameters(node: Node) -> None:
    """Every DESIGN.md parameter (and the mixer's own), with descriptions and ranges."""
    d = node.declare_parameter
    d(
        "controllers",
        [""],
        _descriptor(
            "Learned controllers; each publishes on controllers/<name>/command. Changeable at run time. "
            '[""] = none: the mixer is a twist_mux of its topics.* inputs'
        ),
    )
    d("algorithm", "nac", _descriptor(f"Learner: one of {', '.join(LEARNER_ALGORITHMS)}"))
    declare_learner_parameters(node)
    declare_blocks_parameters(node)
    declare_halving_parameters(node)
    d("exp3_learning_rate", 0.01, _descriptor("EXP3 learning rate", floating_point_range=POSITIVE))
    d(
        "exp3_exploration",
        0.05,
        _descriptor("EXP3 uniform exploration in (0, 1]", floating_point_range=FRACTION),
    )
    d("theta_init", [0.0], _descriptor("initial theta, one per controller ([0.0] = uniform)"))
    d("learning_enabled", True, _descriptor("false freezes theta (still mixes)"))
    d("fixed_probabilities", [0.0], _descriptor("pi for algorithm=fixed; must sum to 1 ([0.0] = uniform)"))
    d(
        "command_timeout",
        0.5,
        _descriptor(
            "seconds after which a silent controller is stale (ROS time in timer mode, steady time in lock-step)",
            floating_point_range=SECONDS,
        ),
    )
    d("controller_timeouts", [""], _descriptor('per-controller timeouts, "name:seconds"; others use command_timeout'))
    d(
        "hold_ticks",
        1,
        _descriptor(
            "dwell: a sampled controller is kept for this many ticks; the learner sees one decision per "
            "hold_ticks ticks (reward summed with discount, discount^hold_ticks between decisions)",
            read_only=True,
            integer_range=[IntegerRange(from_value=1, to_value=10000)],
        ),
    )
    d(
        "tick",
        "state",
        _descriptor(
            "state: one tick per state message (lock-step); timer: rate_hz",
            read_only=True,
            additional_constraints=f"one of {', '.join(TICKS)}",
        ),
    )
    d(
        "rate_hz",
        50.0,
        _descriptor(
            "tick rate for tick=timer",
            read_only=True,
            floating_point_range=[FloatingPointRange(from_value=0.1, to_value=10000.0)],
        ),
    )
    d(
        "forwarding",
        "on_arrival",
        _descriptor(
            "tick=timer: on_arrival forwards the chosen controller's messages as they arrive until the next tick "
            "(its latest once at the tick, unless already forwarded); per_tick forwards its latest message once per "
            "tick (sample-and-hold, for an actuator that wants the tick rate). Lock-step forwards each answer once",
            read_only=True,
            additional_constraints=f"one of {', '.join(FORWARDING)}",
        ),
    )
    d(
        "reward_aggregation",
        "mean",
        _descriptor(
            "tick=timer: a tick's reward from the reward messages received during it, up to a done (mean, sum or "
            "latest); a tick with none takes the latest reward of the episode, or 0 under sum (counted: "
            "ticks_without_reward), and before the first one its transition is dropped. Lock-step pairs rewards "
            "first-in first-out and ignores this. Changeable at run time",
            additional_constraints=f"one of {', '.join(REWARD_AGGREGATIONS)}",
        ),
    )
    d(
        "state_timeout",
        1.0,
        _descriptor("seconds without a valid state before /diagnostics warn 'no state'", floating_point_range=SECONDS),
    )
    d("seed", 0, _descriptor("seed of the controller sampling", read_only=True,
                             integer_range=[IntegerRange(from_value=0, to_value=2**63 - 1)]))
    d("checkpoint_path", "", _descriptor("learned state file; empty = no checkpoints", read_only=True))
    d("checkpoint_period", 1000, _descriptor("ticks between checkpoints", integer_range=COUNT))
    d(
        "command_type",
        "std_msgs/msg/Int32",
        _descriptor("message type of every command topic; empty = discover it from the graph", read_only=True),
    )
    d(
        "state_type",
        "sensor_msgs/msg/JointState",
        _descriptor("JointState or std_msgs/msg/Float64MultiArray; empty = discover it from the graph", read_only=True),
    )
    d("state_size", 0, _descriptor("values per state; 0 = take it from the first state", read_only=True,
                                   integer_range=[IntegerRange(from_value=0, to_value=1_000_000)]))
    d("state_limits", [0.0], _descriptor("[low, high]: states with a value outside are rejected; [0.0] = none"))
    d("reward_limits", [0.0], _descriptor("[low, high]: rewards outside are rejected; [0.0] = none"))
    d("command_limits", [0.0], _descriptor("[low, high] clamp for numeric commands; [0.0] = none"))
    d(
        "max_cycle_rows",
        100000,
        _descriptor(
            "most transitions one ACIL cycle may hold in memory (max(H, B); with whole_cycle T_c * H + B): "
            "batch sizes beyond are refused",
            integer_range=[IntegerRange(from_value=1, to_value=100_000_000)],
        ),
    )
    d(
        "command_size",
        0,
        _descriptor(
            "values per array command (e.g. Float64MultiArray); others are rejected and counted; "
            "0 = the size of the first valid one",
            integer_range=[IntegerRange(from_value=0, to_value=100000)],
        ),
    )
    d(
        "done_topic",
        "",
        _descriptor("std_msgs/Bool episode-end flag per step (episodic simulators); empty = none", read_only=True),
    )
    d(
        "truncated_topic",
        "",
        _descriptor("std_msgs/Bool per step: the episode ending was a cut (a time limit), bootstrapped through; "
                    "needs done_topic; empty = every ending is a termination", read_only=True),
    )
    declare_guard_parameters(node)


def unset(values: Sequence[Any] | None) -> bool:
    """True for the "not set" conventions of list parameters: [], [0.0], [""]."""
    return values is None or len(values) == 0 or list(values) in ([0.0], [""])


def limits_of(values: Sequence[float]) -> tuple[float, ...]:
    return () if unset(values) else (float(values[0]), float(values[1]))


def string_list(values: Sequence[str] | None) -> list[str]:
    return [] if unset(values) else [v for v in values if v]


def parse_controller_timeouts(entries: Sequence[str] | None) -> dict[str, float]:
    """["name:seconds", ...] -> {name: seconds}; ValueError naming the bad entry."""
    timeouts = {}
    for entry in string_list(entries):
        name, sep, seconds = entry.partition(":")
        try:
            value = float(seconds)
        except ValueError:
            value = math.nan
        if not sep or not name or not math.isfinite(value) or value <= 0:
            raise ValueError(f'controller_timeouts entry {entry!r} is not "name:seconds" with seconds > 0')
        timeouts[name.strip()] = value
    return timeouts


def learner_settings(values: Mapping[str, Any], num_controllers: int) -> dict[str, Any]:
    """The learner factory's settings from parameter values; list values of the wrong size mean unset."""
    names = ("theta_init", "exp3_learning_rate", "exp3_exploration", "fixed_probabilities", "seed")
    settings = {**acil_settings(values), **blocks_settings(values), **halving_settings(values),
                **{name: values.get(name) for name in names}}
    for name in ("theta_init", "fixed_probabilities"):
        value = list(settings.get(name) or [])
        settings[name] = value if len(value) == num_controllers and not unset(value) else None
    return settings


def _check_limits(name: str, values: Sequence[float]) -> None:
    if unset(values):
        return
    if len(values) != 2 or not all(math.isfinite(v) for v in values) or values[0] > values[1]:
        raise ValueError(f"{name} must be [low, high] with finite low <= high (or [0.0] for none)")


def _check_learner(
    changes: Mapping[str, Any], merged: Mapping[str, Any], controllers: list[str], algorithm: str
) -> None:
    settings = learner_settings(merged, len(controllers))
    resolve(settings)  # variant, robust_addons and features agree
    if algorithm == "auto":  # checked as the learner it becomes for this mixer
        tick = merged["hold_ticks"] / merged["rate_hz"] if merged["tick"] == "timer" else None
        time_scale = TimeScale(episodic=bool(merged["done_topic"]), tick_seconds=tick)
        algorithm, settings = pick(time_scale)[0], auto_settings(settings, time_scale)
    refuse_contextual(algorithm, settings)
    if algorithm in ("nac", "ac"):
        acil_config(algorithm, settings)  # ValueError naming the bad field
        check_cycle_rows(settings, int(merged["max_cycle_rows"]), list(changes))
    elif algorithm in ("spge", "exp3", "blocks", "halving"):
        make_learner(algorithm, len(controllers), 1, own_settings(algorithm, settings))
    theta = changes.get("theta_init")
    bad_theta = theta is not None and not unset(theta)
    if bad_theta and (len(theta) != len(controllers) or not all(math.isfinite(t) for t in theta)):
        raise ValueError(f"theta_init needs {len(controllers)} finite values, got {list(theta)}")
    fixed = merged["fixed_probabilities"]
    # after a controllers change the fixed learner is resized in place; the old vector is only checked when set
    if ("fixed_probabilities" in changes or (algorithm == "fixed" and "algorithm" in changes)) and not unset(fixed):
        try:
            check_probabilities(fixed, len(controllers))
        except ValueError as error:
            raise ParameterProblem("fixed_probabilities", fixed, str(error),
                                   f"{len(controllers)} non-negative numbers summing to 1; [0.0] = uniform") from None


def validate_changes(changes: Mapping[str, Any], current: Mapping[str, Any]) -> None:
    """ValueError with the reason if applying `changes` to `current` leaves a bad configuration."""
    merged = {**current, **changes}
    controllers = string_list(merged["controllers"])
    if "controllers" in changes and bool(controllers) != bool(string_list(current["controllers"])):
        raise ValueError("learning cannot be switched on or off at run time: restart with (or without) controllers")
    if len(set(controllers)) != len(controllers):
        raise ValueError(f"controllers must be unique names, got {controllers}")
    bad = [name for name in controllers if not _NAME.match(name)]
    if bad:
        raise ValueError(f"controller names must be letters, digits and _ (a topic name token): {bad}")
    if merged["variant"] not in VARIANTS:  # resolve() would read '' as the default
        raise ValueError(f"variant {merged['variant']!r} is not one of {', '.join(VARIANTS)}")
    if merged["tick"] not in TICKS:
        raise ValueError(f"tick {merged['tick']!r} is not one of {', '.join(TICKS)}")
    check_aggregation(merged["reward_aggregation"])  # ValueError naming reward_aggregation
    check_forwarding(merged["forwarding"])  # ValueError naming forwarding
    make_features(merged["features"], 1, merged["feature_scale"])  # ValueError naming features or feature_scale
    check_policy_features(merged["policy_features"])  # ValueError naming policy_features
    if merged["state_size"] > 0:  # the fields it names must exist
        make_policy_features(merged["policy_features"], merged["state_size"], merged["policy_feature_scale"])
    algorithm = merged["algorithm"]
    if algorithm not in LEARNER_ALGORITHMS:
        raise ValueError(f"unknown algorithm {algorithm!r}; expected one of {', '.join(LEARNER_ALGORITHMS)}")
    check_message_types(changes)
    if not controllers:  # a twist_mux: no learner, but its settings are checked as for one controller
        check_without_controllers({name: merged[name] for name in PER_CONTROLLER if not unset(merged[name])})
    _check_learner(changes, merged, controllers or [""], algorithm)
    for name in ("command_limits", "state_limits", "reward_limits"):
        _check_limits(name, merged[name])
    if merged["truncated_topic"] and not merged["done_topic"]:  # a cut is an episode end: done says when
        raise ValueError(f"truncated_topic {merged['truncated_topic']!r} needs done_topic; set both, or neither")
    if not (math.isfinite(merged["command_timeout"]) and merged["command_timeout"] > 0):
        raise ValueError("command_timeout must be a positive number of seconds")
    timeouts = parse_controller_timeouts(merged["controller_timeouts"])
    unknown = sorted(set(timeouts) - set(controllers))
    if "controller_timeouts" in changes and unknown:
        raise ValueError(f"controller_timeouts name controllers that do not exist: {unknown}")
    if not 0.0 < merged["exp3_exploration"] <= 1.0:
        raise ValueError("exp3_exploration must be in (0, 1]")
    check_guard(merged, controllers, "controllers" in changes and controllers != string_list(current["controllers"]))
