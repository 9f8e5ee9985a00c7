"""A mixer checkpoint as an off-policy candidate: pi_Theta(. | s_t) at every logged state.

A contextual mixture softmax(Theta f(s)) is evaluated exactly like a fixed one (off_policy): the
log holds s_t and the probabilities each tick's controller was drawn from, so the candidate's
probabilities at the same s_t give the importance ratios. The checkpoint (what the mixer node
saves: controllers, algorithm, learner state) is checked in full before any of it is used: its
controllers must be the log's, its learner ACIL's, its Theta finite and of the shape its policy
features give for the log's state size.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from improper_ros.core.checkpoint import CheckpointError, load_checkpoint
from improper_ros.core.contextual_policy import ContextualPolicy
from improper_ros.core.policy_features import STATIONARY


def _field(mapping: Any, key: str, kind: type, where: str) -> Any:
    value = mapping.get(key) if isinstance(mapping, dict) else None
    if not isinstance(value, kind):
        raise ValueError(f"{where} has no {key} ({kind.__name__})")
    return value


def candidate_probabilities(path: Path | str, controllers: list[str], states: np.ndarray) -> np.ndarray:
    """T x M: the checkpoint's pi_Theta(. | s_t) for the T logged states (ValueError saying what does not fit)."""
    try:
        payload = load_checkpoint(path)
    except CheckpointError as error:
        raise ValueError(str(error)) from None
    if payload is None:
        raise ValueError(f"checkpoint {path} does not exist")
    where = f"checkpoint {path}"
    saved_controllers = _field(payload, "controllers", list, where)
    if saved_controllers != controllers:
        raise ValueError(f"{where} is for controllers {saved_controllers}, the log mixes {controllers}")
    learner = _field(payload, "learner", dict, where)
    fingerprint = _field(learner, "fingerprint", dict, f"{where}'s learner")
    if fingerprint.get("learner") != "acil":
        raise ValueError(f"{where} holds a {fingerprint.get('learner')!r} learner; a candidate policy needs ACIL's "
                         "Theta (the fixed mixtures of the others are --candidate values)")
    spec = fingerprint.get("policy_features", STATIONARY)
    scale = fingerprint.get("policy_feature_scale", 1.0)
    if not isinstance(spec, str) or isinstance(scale, bool) or not isinstance(scale, int | float):
        raise ValueError(f"{where} has malformed policy_features / policy_feature_scale")
    theta = _field(learner, "theta", list, f"{where}'s learner")
    if not all(isinstance(t, int | float) and not isinstance(t, bool) for t in theta):
        raise ValueError(f"{where}'s theta is not a list of numbers")
    theta_arr = np.asarray(theta, dtype=float)
    states = np.asarray(states, dtype=float)
    if states.ndim != 2 or len(states) == 0:
        raise ValueError("the log has no states: a contextual candidate needs s_t for every tick")
    policy = ContextualPolicy(spec, float(scale), len(controllers), states.shape[1])
    if theta_arr.size != len(controllers) * policy.dim or not np.all(np.isfinite(theta_arr)):
        raise ValueError(f"{where}'s theta has {theta_arr.size} weights, not {len(controllers)} x {policy.dim} "
                         f"finite ones (policy_features {spec!r} on a state of {states.shape[1]})")
    return np.array([policy.probabilities(theta_arr, state) for state in states])
