"""The complete check of a checkpoint's content, done before any of it is used.

A checkpoint is JSON, so anything can be in it: a row of the wrong type, theta of the wrong length,
NaN theta, `tick: Infinity`, strings where numbers belong. Every field is checked here for its
type, its length, its finiteness and its range; a learner's load_state_dict calls its check first,
so a checkpoint that fails changes nothing. The mixer checks the whole file at start-up (state_dim
unknown yet: rows need only agree with each other) and the learner checks again, with its own sizes,
when the first state builds it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from improper_ros.core.acil_addons import ADDON_NAMES

ACIL_PHASES = ("critic", "actor")


class CheckpointInvalid(ValueError):
    """A checkpoint's content is not what a mixer writes; str() says which field and why."""


class CheckpointMismatch(ValueError):
    """A valid checkpoint of another mixer (other controllers, algorithm or sizes)."""


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:37]}..."


def _fail(where: str, expected: str, value: Any) -> CheckpointInvalid:
    return CheckpointInvalid(f"{where} must be {expected}, got {_shown(value)}")


def check_int(value: Any, where: str, low: int = 0, high: int | None = None) -> int:
    """JSON ints only (a float tick, True or Infinity is not an int)."""
    if type(value) is not int or value < low or (high is not None and value > high):
        bound = f"in {low}..{high}" if high is not None else f">= {low}"
        raise _fail(where, f"an integer {bound}", value)
    return value


def check_float(value: Any, where: str, low: float = -math.inf) -> float:
    if type(value) not in (int, float) or not math.isfinite(value) or value < low:
        raise _fail(where, "a finite number" + (f" >= {low}" if low > -math.inf else ""), value)
    return float(value)


def check_floats(value: Any, where: str, length: int | None = None) -> list[float]:
    """A list of finite numbers (of `length` when given)."""
    if not isinstance(value, list) or (length is not None and len(value) != length):
        raise _fail(where, "a list" + (f" of {length} finite numbers" if length is not None else ""), value)
    for i, item in enumerate(value):
        check_float(item, f"{where}[{i}]")
    return value


def check_rng_state(value: Any, where: str) -> None:
    """A numpy bit generator state, tried on a throwaway generator."""
    if not isinstance(value, dict):
        raise _fail(where, "a numpy bit generator state (an object)", value)
    try:
        np.random.default_rng().bit_generator.state = value
    except (TypeError, ValueError, KeyError, OverflowError) as error:
        raise CheckpointInvalid(f"{where} is not a PCG64 state ({error})") from None


def check_rows(value: Any, where: str, num_controllers: int, state_dim: int | None) -> None:
    """Transitions as rows.encode_rows writes them: [s, m, r, s', p or null, done]; s and s' of one size."""
    if not isinstance(value, list):
        raise _fail(where, "a list of rows", value)
    size = state_dim
    for i, row in enumerate(value):
        at = f"{where}[{i}]"
        if not isinstance(row, list) or len(row) != 6:
            raise _fail(at, "a row [s, m, r, s', p, done]", row)
        s, m, r, s2, p, done = row
        size = len(s) if size is None and isinstance(s, list) else size
        check_floats(s, f"{at}.s", size)
        check_int(m, f"{at}.m", 0, num_controllers - 1)
        check_float(r, f"{at}.r")
        check_floats(s2, f"{at}.s'", size)
        if p is not None:
            check_floats(p, f"{at}.p", num_controllers)
        if type(done) is not bool:
            raise _fail(f"{at}.done", "true or false", done)


def _check_object(value: Any, where: str, required: tuple[str, ...], optional: tuple[str, ...] = ()) -> dict:
    if not isinstance(value, dict):
        raise _fail(where, "an object", value)
    missing = [key for key in required if key not in value]
    unknown = sorted(set(value) - set(required) - set(optional))
    if missing:
        raise CheckpointInvalid(f"{where} lacks {', '.join(missing)}")
    if unknown:
        raise CheckpointInvalid(f"{where} has unknown fields {_shown(unknown)}")
    return value


def check_acil_state(state: Any, num_controllers: int | None, state_dim: int | None = None,
                     critic_size: int | None = None) -> None:
    """ACIL.state_dict(): theta and output_theta of M (M x d, flat, for a contextual policy), w of the
    critic's size, rows, addons, counters.

    A size given as None is the file's own (M: theta's length; the critic: the fingerprint's), so
    a file can be checked for consistency before the learner it must fit is known.
    """
    fields = ("theta", "w", "phase", "critic_iteration", "rows", "steps", "actor_updates", "critic_resets",
              "last_td_scale", "output_theta", "output_rng", "addons", "fingerprint")
    state = _check_object(state, "learner", fields[:2], fields[2:])
    fingerprint = state.get("fingerprint", {})
    if not isinstance(fingerprint, dict):
        raise _fail("learner.fingerprint", "an object", fingerprint)
    # a contextual policy (policy_features other than none) keeps Theta, M x d, flat in theta
    contextual = fingerprint.get("policy_features", "none") != "none"
    theta_size = len(check_floats(state["theta"], "learner.theta", None if contextual else num_controllers))
    if num_controllers is None:
        declared_m = fingerprint.get("controllers")
        num_controllers = declared_m if type(declared_m) is int and declared_m > 0 else theta_size
    if theta_size == 0 or theta_size % num_controllers:
        raise _fail("learner.theta", f"{num_controllers} x d finite numbers (d policy features)", state["theta"])
    declared = fingerprint.get("critic")
    if critic_size is None and type(declared) is int:
        critic_size = declared
    check_floats(state["w"], "learner.w", critic_size)
    if state.get("phase", "critic") not in ACIL_PHASES:
        raise _fail("learner.phase", f"one of {ACIL_PHASES}", state["phase"])
    for counter in ("critic_iteration", "steps", "actor_updates", "critic_resets"):
        check_int(state.get(counter, 0), f"learner.{counter}")
    check_float(state.get("last_td_scale", 0.0), "learner.last_td_scale", low=0.0)
    check_rows(state.get("rows", []), "learner.rows", num_controllers, state_dim)
    if state.get("output_theta"):
        check_floats(state["output_theta"], "learner.output_theta", theta_size)
    elif state.get("output_theta", []) != []:
        raise _fail("learner.output_theta", f"a list of {theta_size} finite numbers", state["output_theta"])
    if state.get("output_rng"):
        check_rng_state(state["output_rng"], "learner.output_rng")
    addons = _check_object(state.get("addons", {}), "learner.addons", (), ADDON_NAMES)
    for name in set(addons) - {"whole_cycle", "kesten"}:
        if addons[name] != {}:
            raise _fail(f"learner.addons.{name}", "{} (the add-on keeps no state)", addons[name])
    if "whole_cycle" in addons:
        rows = _check_object(addons["whole_cycle"], "learner.addons.whole_cycle", (), ("rows",))
        check_rows(rows.get("rows", []), "learner.addons.whole_cycle.rows", num_controllers, state_dim)
    if "kesten" in addons:
        kesten = _check_object(addons["kesten"], "learner.addons.kesten", (), ("gain", "last_step"))
        if kesten.get("gain"):
            check_floats(kesten["gain"], "learner.addons.kesten.gain", theta_size)
            check_floats(kesten.get("last_step"), "learner.addons.kesten.last_step", theta_size)


def check_spge_state(state: Any, num_controllers: int) -> None:
    """SPGE.state_dict(): theta of M, the plan's directions of M each, the estimate in progress."""
    fields = ("theta", "plan", "run", "sign", "rollout", "rollout_return", "rollout_steps", "returns",
              "run_means", "plus_mean", "updates", "rollouts_done", "steps", "rng")
    state = _check_object(state, "learner", fields[:2], fields[2:])
    check_floats(state["theta"], "learner.theta", num_controllers)
    if not isinstance(state["plan"], list):
        raise _fail("learner.plan", "a list of directions", state["plan"])
    for i, direction in enumerate(state["plan"]):
        check_floats(direction, f"learner.plan[{i}]", num_controllers)
    if state.get("sign", 1) not in (1, -1) or type(state.get("sign", 1)) is not int:
        raise _fail("learner.sign", "1 or -1", state["sign"])
    for counter in ("run", "rollout", "rollout_steps", "updates", "rollouts_done", "steps"):
        check_int(state.get(counter, 0), f"learner.{counter}")
    check_float(state.get("rollout_return", 0.0), "learner.rollout_return")
    check_float(state.get("plus_mean", 0.0), "learner.plus_mean")
    check_floats(state.get("returns", []), "learner.returns")
    check_floats(state.get("run_means", []), "learner.run_means")
    if state.get("rng"):
        check_rng_state(state["rng"], "learner.rng")


def check_blocks_state(state: Any, num_controllers: int) -> None:
    """Blocks.state_dict(): theta, its average and the pair's direction of M; the pair in progress."""
    fields = ("theta", "average", "direction", "mode", "sign", "turn", "turn_length", "sums", "counts",
              "episode_return", "episode_steps", "feature_sums", "baseline", "mean_square", "updates", "steps", "rng",
              "fingerprint")
    state = _check_object(state, "learner", fields[:3], fields[3:])
    for name in fields[:3]:
        check_floats(state[name], f"learner.{name}", num_controllers)
    if state.get("mode", "ticks") not in ("ticks", "episodes"):
        raise _fail("learner.mode", "ticks or episodes", state.get("mode"))
    if type(state.get("sign", 1)) is not int or state.get("sign", 1) not in (1, -1):
        raise _fail("learner.sign", "1 or -1", state.get("sign"))
    for counter in ("turn", "turn_length", "episode_steps", "updates", "steps"):
        check_int(state.get(counter, 0), f"learner.{counter}")
    check_floats(state.get("sums", [0.0, 0.0]), "learner.sums", 2)
    counts = state.get("counts", [0, 0])
    if not isinstance(counts, list) or len(counts) != 2:
        raise _fail("learner.counts", "a list of 2 integers", counts)
    for i, count in enumerate(counts):
        check_int(count, f"learner.counts[{i}]")
    check_float(state.get("episode_return", 0.0), "learner.episode_return")
    sums = state.get("feature_sums", [])
    if not isinstance(sums, list) or len(sums) not in (0, 2):
        raise _fail("learner.feature_sums", "[] or two lists of finite numbers", sums)
    for i, row in enumerate(sums):
        check_floats(row, f"learner.feature_sums[{i}]", len(sums[0]))
    _check_baseline(state.get("baseline", {}))
    check_float(state.get("mean_square", 0.0), "learner.mean_square", low=0.0)
    _check_fingerprint_and_rng(state)


def _check_baseline(value: Any) -> None:
    """A ContextBaseline.state_dict() ({} without a context)."""
    baseline = _check_object(value, "learner.baseline", (), ("averages", "gram", "moment"))
    if baseline:
        moment = check_floats(baseline.get("moment"), "learner.baseline.moment")
        gram = baseline.get("gram")
        if not isinstance(gram, list) or len(gram) != len(moment):
            raise _fail("learner.baseline.gram", f"{len(moment)} rows", gram)
        for i, row in enumerate(gram):
            check_floats(row, f"learner.baseline.gram[{i}]", len(moment))
        if baseline.get("averages") is not None:
            if not isinstance(baseline["averages"], list):
                raise _fail("learner.baseline.averages", "a list of rows", baseline["averages"])
            for i, row in enumerate(baseline["averages"]):
                check_floats(row, f"learner.baseline.averages[{i}]")


def _check_fingerprint_and_rng(state: dict) -> None:
    if not isinstance(state.get("fingerprint", {}), dict):
        raise _fail("learner.fingerprint", "an object", state.get("fingerprint"))
    if state.get("rng"):
        check_rng_state(state["rng"], "learner.rng")


def check_halving_state(state: Any, num_controllers: int) -> None:
    """Halving.state_dict(): the grid of mixtures over M, the race's arms, scores and block in progress."""
    fields = ("arms", "active", "schedule", "round", "block_length", "sums", "counts", "feature_sums", "baseline",
              "winner", "steps", "rng", "fingerprint")
    state = _check_object(state, "learner", fields[:3], fields[3:])
    arms = state["arms"]
    if not isinstance(arms, list) or not arms:
        raise _fail("learner.arms", "a non-empty list of mixtures", arms)
    for i, arm in enumerate(arms):
        values = check_floats(arm, f"learner.arms[{i}]", num_controllers)
        if min(values) < 0.0 or abs(sum(values) - 1.0) > 1e-9:
            raise _fail(f"learner.arms[{i}]", f"{num_controllers} probabilities summing to 1", arm)
    for name in ("active", "schedule"):
        indices = state[name]
        if not isinstance(indices, list) or (name == "active" and not indices):
            raise _fail(f"learner.{name}", "a list of arm indices", indices)
        for i, index in enumerate(indices):
            check_int(index, f"learner.{name}[{i}]", 0, len(arms) - 1)
    for counter in ("round", "block_length", "steps"):
        check_int(state.get(counter, 0), f"learner.{counter}")
    check_int(state.get("winner", -1), "learner.winner", -1, len(arms) - 1)
    if state.get("winner", -1) < 0 and not state["schedule"]:
        raise _fail("learner.schedule", "the arms still to play (the race is not decided)", state["schedule"])
    check_floats(state.get("sums", [0.0] * len(arms)), "learner.sums", len(arms))
    counts = state.get("counts", [0] * len(arms))
    if not isinstance(counts, list) or len(counts) != len(arms):
        raise _fail("learner.counts", f"a list of {len(arms)} integers", counts)
    for i, count in enumerate(counts):
        check_int(count, f"learner.counts[{i}]")
    sums = state.get("feature_sums", [])
    if not isinstance(sums, list) or len(sums) != len(arms):
        raise _fail("learner.feature_sums", f"{len(arms)} lists of finite numbers", sums)
    for i, row in enumerate(sums):
        check_floats(row, f"learner.feature_sums[{i}]", len(sums[0]))
    _check_baseline(state.get("baseline", {}))
    _check_fingerprint_and_rng(state)


def check_exp3_state(state: Any, num_controllers: int) -> None:
    """Exp3.state_dict(): log-weights of M; the reward range seen (+-Infinity before the first reward)."""
    state = _check_object(state, "learner", ("log_weights", "steps", "low", "high"))
    check_floats(state["log_weights"], "learner.log_weights", num_controllers)
    check_int(state["steps"], "learner.steps")
    for bound, empty in (("low", math.inf), ("high", -math.inf)):
        value = state[bound]
        if value != empty:
            check_float(value, f"learner.{bound}")


def check_fixed_state(state: Any, num_controllers: int) -> None:
    """FixedMixture.state_dict(): a probability vector of M and a step count."""
    state = _check_object(state, "learner", ("probabilities", "steps"))
    probabilities = check_floats(state["probabilities"], "learner.probabilities", num_controllers)
    if min(probabilities, default=0.0) < 0 or abs(sum(probabilities) - 1.0) > 1e-6:
        raise _fail("learner.probabilities", "non-negative and summing to 1", probabilities)
    check_int(state["steps"], "learner.steps")


LEARNER_CHECKS: Mapping[str, Callable[[Any, int], None]] = {
    "nac": check_acil_state, "ac": check_acil_state, "spge": check_spge_state,
    "exp3": check_exp3_state, "fixed": check_fixed_state, "blocks": check_blocks_state,
    "halving": check_halving_state,
}
MIXER_FIELDS = ("controllers", "algorithm", "learner", "rng", "tick", "ticks")


def check_mixer_checkpoint(payload: Any, controllers: list[str], algorithm: str) -> None:
    """The whole of a mixer checkpoint (MixerCore.checkpoint() plus saved_at) as load_checkpoint returns it.

    CheckpointMismatch when it is valid but another mixer's, CheckpointInvalid when any field is wrong.
    """
    payload = _check_object(payload, "checkpoint", MIXER_FIELDS, ("saved_at",))
    names = payload["controllers"]
    if not isinstance(names, list) or not all(isinstance(name, str) for name in names):
        raise _fail("controllers", "a list of names", names)
    if not isinstance(payload["algorithm"], str):
        raise _fail("algorithm", "a string", payload["algorithm"])
    check_int(payload["tick"], "tick", low=-1)  # -1: saved before the first tick
    check_int(payload["ticks"], "ticks")
    if "saved_at" in payload:
        check_float(payload["saved_at"], "saved_at", low=0.0)
    check_rng_state(payload["rng"], "rng")
    if names != controllers:
        raise CheckpointMismatch(f"checkpoint is for controllers {_shown(names)}, not {controllers}")
    if payload["algorithm"] != algorithm:
        raise CheckpointMismatch(f"checkpoint is for algorithm {payload['algorithm']!r}, this mixer runs "
                                 f"{algorithm!r}")
    LEARNER_CHECKS[algorithm](payload["learner"], len(controllers))
