"""Build a mixture learner by name, from one flat settings mapping.

The mixer node and the experiments both go through here, so a parameter
means the same thing in a YAML file, on the command line and in a test.
A setting that is None is unset. A setting of another algorithm (spge with
actor_step_size, exp3 with critic_batch, fixed with spge_rollout_length) is
refused, naming the algorithms it belongs to: it would silently do nothing.
Names no algorithm has are the caller's to check (api.settings refuses them
with the nearest valid ones); the mixer, which holds every learner's
parameters at once, hands over own_settings(algorithm, ...) only.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from typing import Any

from improper_ros.core.acil_variants import VARIANT_FIELDS, build_acil
from improper_ros.core.baselines import Exp3, FixedMixture
from improper_ros.core.blocks import Blocks, BlocksConfig
from improper_ros.core.halving import Halving, HalvingConfig
from improper_ros.core.learner import Learner
from improper_ros.core.policy_features import STATIONARY
from improper_ros.core.time_scale import TimeScale, pick

LEARNER_ALGORITHMS = ("nac", "ac", "spge", "exp3", "fixed", "blocks", "halving", "auto")

SPGE_FIELDS = ("learning_rate", "runs", "rollouts", "rollout_length", "discount", "perturbation", "gradient_norm")
BLOCKS_FIELDS = tuple(f.name for f in fields(BlocksConfig) if f.name != "theta_init")  # blocks_<field> settings
HALVING_FIELDS = tuple(f.name for f in fields(HalvingConfig) if f.name != "theta_init")  # halving_<field> settings

COMMON_SETTINGS = ("algorithm", "seed")
_ACIL_SETTINGS = ("variant", "theta_init", *VARIANT_FIELDS)
# the settings each algorithm reads (besides COMMON_SETTINGS); variant=paper also selects the paper's SPGE
OWN_SETTINGS: dict[str, tuple[str, ...]] = {
    "nac": _ACIL_SETTINGS,
    "ac": _ACIL_SETTINGS,
    "spge": ("variant", "theta_init", *(f"spge_{name}" for name in SPGE_FIELDS)),
    "exp3": ("theta_init", "exp3_learning_rate", "exp3_exploration"),
    "fixed": ("fixed_probabilities",),
    "blocks": ("theta_init", *(f"blocks_{name}" for name in BLOCKS_FIELDS)),
    "halving": ("theta_init", *(f"halving_{name}" for name in HALVING_FIELDS)),
}
# auto becomes nac or blocks (core.time_scale): it takes the settings of both, the one it becomes reads its own
OWN_SETTINGS["auto"] = tuple(dict.fromkeys((*OWN_SETTINGS["nac"], *OWN_SETTINGS["blocks"])))


def own_settings(algorithm: str, settings: Mapping[str, Any]) -> dict[str, Any]:
    """The part of `settings` that `algorithm` reads (and names no algorithm has, for the caller to judge)."""
    foreign = {name for own in OWN_SETTINGS.values() for name in own} - set(OWN_SETTINGS.get(algorithm, ()))
    return {name: value for name, value in settings.items() if name not in foreign or name in COMMON_SETTINGS}


def refuse_foreign_settings(algorithm: str, settings: Mapping[str, Any]) -> None:
    """ValueError naming every set (not None) setting of another algorithm and the algorithms it belongs to.

    policy_features "none" is every learner's (the stationary mixture); any other value is refused by
    refuse_contextual with its own reason.
    """
    own = set(OWN_SETTINGS[algorithm]) | set(COMMON_SETTINGS)
    problems = []
    for name, value in settings.items():
        if value is None or name in own or (name == "policy_features" and value == STATIONARY):
            continue
        owners = [other for other, names in OWN_SETTINGS.items() if name in names and other != "auto"]
        if owners:
            problems.append(f"{name} (a setting of {', '.join(owners)})")
    if problems:
        raise ValueError(f"{algorithm} does not take {'; '.join(problems)}: remove it, or choose that algorithm")


def refuse_contextual(algorithm: str, settings: Mapping[str, Any]) -> None:
    """ValueError if `settings` ask a stationary-only learner (spge, exp3, fixed) for a contextual policy."""
    if algorithm not in ("nac", "ac") and settings.get("policy_features") not in (None, STATIONARY):
        raise ValueError(f"policy_features {settings['policy_features']!r}: {algorithm} learns a stationary mixture "
                         "only; a contextual one is learned by nac or ac (or set policy_features to none)")


def resolve_auto(algorithm: str, settings: Mapping[str, Any], time_scale: TimeScale | None) -> tuple[str, dict]:
    """(algorithm, settings): `auto` replaced by the rule's pick for `time_scale`, its settings under the caller's."""
    if algorithm != "auto":
        return algorithm, dict(settings)
    if time_scale is None:
        raise ValueError("algorithm auto picks by the task's time scale: give it (learn_mixture and the mixer do), "
                         "or name an algorithm")
    picked, defaults = pick(time_scale)
    given = {name: value for name, value in own_settings(picked, settings).items() if value is not None}
    return picked, {**defaults, **given}


def make_learner(algorithm: str, num_controllers: int, state_dim: int, settings: Mapping[str, Any],
                 time_scale: TimeScale | None = None) -> Learner:
    """A learner for `algorithm` (auto: the rule of core.time_scale for `time_scale`); raises ValueError
    with the reason for bad settings."""
    if algorithm not in LEARNER_ALGORITHMS:
        raise ValueError(f"unknown algorithm {algorithm!r}; expected one of {', '.join(LEARNER_ALGORITHMS)}")
    refuse_foreign_settings(algorithm, settings)
    algorithm, settings = resolve_auto(algorithm, settings, time_scale)
    refuse_contextual(algorithm, settings)
    if algorithm in ("nac", "ac"):
        return build_acil(algorithm, num_controllers, state_dim, settings)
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
    if algorithm == "blocks":
        return Blocks(blocks_config(settings), num_controllers, seed=int(settings.get("seed") or 0))
    if algorithm == "halving":
        return Halving(halving_config(settings), num_controllers, seed=int(settings.get("seed") or 0))
    raise AssertionError(f"{algorithm} is in LEARNER_ALGORITHMS but has no builder")


def blocks_config(settings: Mapping[str, Any]) -> BlocksConfig:
    """The BlocksConfig of `settings`: its blocks_<field> values over the defaults (not validated here)."""
    theta = settings.get("theta_init")
    values = {name: settings[f"blocks_{name}"] for name in BLOCKS_FIELDS if settings.get(f"blocks_{name}") is not None}
    if isinstance(values.get("context"), str):  # the mixer's parameter: "4" or "4,1"; "" = none
        values["context"] = context_fields(values["context"])
    return BlocksConfig(**values, theta_init=list(theta) if theta else None)


def halving_config(settings: Mapping[str, Any]) -> HalvingConfig:
    """The HalvingConfig of `settings`: its halving_<field> values over the defaults (not validated here)."""
    theta = settings.get("theta_init")
    values = {name: settings[f"halving_{name}"] for name in HALVING_FIELDS
              if settings.get(f"halving_{name}") is not None}
    if isinstance(values.get("context"), str):  # the mixer's parameter: "4" or "4,1"; "" = none
        values["context"] = context_fields(values["context"], "halving_context")
    return HalvingConfig(**values, theta_init=list(theta) if theta else None)


def context_fields(text: str, name: str = "blocks_context") -> list[int]:
    """State indices from "4" or "4, 1" ("" = none); ValueError naming the parameter `name`."""
    try:
        return [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise ValueError(f"{name} {text!r}: expected comma-separated state indices, e.g. 4") from None
