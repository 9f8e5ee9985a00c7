"""Build a mixture learner by name, from one flat settings mapping.

The mixer node and the experiments both go through here, so a parameter
means the same thing in a YAML file, on the command line and in a test.
Settings a learner does not use are ignored; a setting that is None is unset.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from improper_ros.core.acil_variants import build_acil
from improper_ros.core.baselines import Exp3, FixedMixture
from improper_ros.core.learner import Learner
from improper_ros.core.policy_features import STATIONARY

LEARNER_ALGORITHMS = ("nac", "ac", "spge", "exp3", "fixed")

SPGE_FIELDS = ("learning_rate", "runs", "rollouts", "rollout_length", "discount", "perturbation", "gradient_norm")


def refuse_contextual(algorithm: str, settings: Mapping[str, Any]) -> None:
    """ValueError if `settings` ask a stationary-only learner (spge, exp3, fixed) for a contextual policy."""
    if algorithm not in ("nac", "ac") and settings.get("policy_features") not in (None, STATIONARY):
        raise ValueError(f"policy_features {settings['policy_features']!r}: {algorithm} learns a stationary mixture "
                         "only; a contextual one is learned by nac or ac (or set policy_features to none)")


def make_learner(algorithm: str, num_controllers: int, state_dim: int, settings: Mapping[str, Any]) -> Learner:
    """A learner for `algorithm`; raises ValueError with the reason for bad settings."""
    if algorithm in ("nac", "ac"):
        return build_acil(algorithm, num_controllers, state_dim, settings)
    refuse_contextual(algorithm, settings)
    if algorithm == "spge":
        from improper_ros.core.spge import SPGE, SPGEConfig

        theta = settings.get("theta_init")
        # spge_<field> settings override the paper's (variant=paper) or the fast defaults
        overrides = {k: settings[f"spge_{k}"] for k in SPGE_FIELDS if settings.get(f"spge_{k}") is not None}
        overrides["theta_init"] = list(theta) if theta else None
        config = SPGEConfig(**overrides) if settings.get("variant") == "paper" else SPGEConfig.fast(**overrides)
        config.validate(num_controllers)
        return SPGE(config, num_controllers, seed=int(settings.get("seed") or 0))
    if algorithm == "fixed":
        probs = settings.get("fixed_probabilities")
        if not probs:
            probs = [1.0 / num_controllers] * num_controllers
        return FixedMixture(probs, num_controllers)
    if algorithm == "exp3":
        theta = settings.get("theta_init")
        return Exp3(
            num_controllers,
            learning_rate=float(settings.get("exp3_learning_rate") or 0.01),
            exploration=float(settings.get("exp3_exploration") or 0.05),
            log_weights=list(theta) if theta else None,
        )
    raise ValueError(f"unknown algorithm {algorithm!r}; expected one of {', '.join(LEARNER_ALGORITHMS)}")
