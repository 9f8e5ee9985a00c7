"""ACIL's two named variants, and how one flat settings mapping resolves into a learner.

- paper: Alg. 2-3 exactly (core.acil.ACIL with no add-ons) at the paper's queueing
  hyperparameters, every silent choice at the paper's reading (ACILConfig's defaults).
- robust (the package default): every add-on of core.acil_addons, the hyperparameters they were
  tuned with on the 2-queue system {serve:0, serve:1} (alpha is a step in theta-space once the TD
  errors are standardised; H, T_c short because w is warm-started), and the other reading of
  two silent choices: w_0 warm-started from the previous cycle (what makes short critic phases
  work) and one trajectory with no restarts to rho (restarts bias the critic towards the
  empty-queue transient), reporting the last iterate.

A settings mapping (ROS parameters, CLI options, a test) names a variant and may set any field;
every field it does not set takes the variant's value. `robust_addons` picks a subset of the
add-ons on top of either variant. The features follow the add-ons: quadratic when `quadratic`
is among them, else the variant's linear reading (paper: s / buffer; robust: s / feature_scale).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, fields
from typing import Any

from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.acil_addons import ADDON_NAMES, make_addons
from improper_ros.core.features import FeatureMap

VARIANTS = ("robust", "paper")
# the settings a variant gives a value to: ACILConfig's fields (but algorithm, theta_init, seed) and the add-ons'
ACIL_FIELDS = tuple(f.name for f in fields(ACILConfig) if f.name not in ("algorithm", "theta_init", "seed"))
ADDON_FIELDS = ("robust_addons", "min_gain", "trust_region_radius")
VARIANT_FIELDS = (*ACIL_FIELDS, *ADDON_FIELDS)

PAPER: dict[str, Any] = {
    **{k: v for k, v in asdict(ACILConfig()).items() if k in ACIL_FIELDS},
    "robust_addons": (), "min_gain": 0.005, "trust_region_radius": 0.15,
}
ROBUST: dict[str, Any] = {
    **PAPER,
    "actor_step_size": 1.0, "critic_step_size": 0.5, "critic_batch": 25, "critic_iterations": 2,
    "critic_init": "warm", "restart": "none", "output_iterate": "last",
    "robust_addons": ADDON_NAMES,
}
LINEAR_FEATURES = {"paper": ("buffer_scaled", 1000.0), "robust": ("scaled", 5.0)}
QUADRATIC_SCALE = 5.0  # x = s / 5: queue lengths of a few to tens of packets give x of order 1


def variant_values(variant: str, addons: tuple[str, ...] | list[str] | None = None) -> dict[str, Any]:
    """Every VARIANT_FIELDS value of `variant` (with this add-on subset, None = the variant's own)."""
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    values = dict(PAPER if variant == "paper" else ROBUST)
    if addons is not None:
        values["robust_addons"] = tuple(addons)
    if "quadratic" in values["robust_addons"]:
        values["features"], values["feature_scale"] = "quadratic", QUADRATIC_SCALE
    else:
        values["features"], values["feature_scale"] = LINEAR_FEATURES[variant]
    return values


def resolve(settings: Mapping[str, Any]) -> dict[str, Any]:
    """Every VARIANT_FIELDS value: the ones `settings` sets (not None), the variant's for the rest."""
    variant = settings.get("variant") or "robust"
    addons = settings.get("robust_addons")
    values = variant_values(variant, None if addons is None else _addon_list(addons))
    values.update({k: settings[k] for k in VARIANT_FIELDS if settings.get(k) is not None and k != "robust_addons"})
    values["robust_addons"] = tuple(values["robust_addons"])
    if "quadratic" in values["robust_addons"] and values["features"] != "quadratic":
        raise ValueError(f"robust_addons names quadratic, but features is {values['features']!r}: leave features "
                         "unset, or name the add-ons without quadratic")
    if not 0.0 < values["min_gain"] <= 1.0:
        raise ValueError(f"min_gain must be in (0, 1], got {values['min_gain']!r}")
    if not 0.0 < values["trust_region_radius"] < float("inf"):
        raise ValueError(f"trust_region_radius must be a positive number, got {values['trust_region_radius']!r}")
    return values


def _addon_list(addons: Any) -> list[str]:
    names = [str(a) for a in addons if str(a)]
    if len(set(names)) != len(names):
        raise ValueError(f"robust_addons has duplicates: {names}")
    make_addons(names)  # ValueError for unknown names
    return names


def acil_config(algorithm: str, settings: Mapping[str, Any]) -> ACILConfig:
    """The ACILConfig that `settings` resolves to (validated)."""
    return _config(algorithm, settings, resolve(settings))


def _config(algorithm: str, settings: Mapping[str, Any], values: Mapping[str, Any]) -> ACILConfig:
    theta = settings.get("theta_init")
    config = ACILConfig(
        algorithm=algorithm, theta_init=list(theta) if theta else None, seed=int(settings.get("seed") or 0),
        **{k: values[k] for k in ACIL_FIELDS},
    )
    config.validate()
    return config


def build_acil(algorithm: str, num_controllers: int, state_dim: int, settings: Mapping[str, Any],
               phi: FeatureMap | None = None) -> ACIL:
    """phi: critic features in place of the settings' (ACIL's phi)."""
    values = resolve(settings)
    addons = make_addons(list(values["robust_addons"]), float(values["min_gain"]),
                         float(values["trust_region_radius"]))
    return ACIL(_config(algorithm, settings, values), num_controllers, state_dim, addons, phi)


def paper_deviations(settings: Mapping[str, Any]) -> dict[str, tuple[Any, Any]]:
    """{field: (value, the paper's value)} for every field where `settings` differs from variant paper."""
    values = resolve(settings)
    paper = variant_values("paper")
    addons_used = set(values["robust_addons"]) - {"quadratic"}
    out = {}
    for name in VARIANT_FIELDS:
        if name == "min_gain" and "kesten" not in addons_used:
            continue  # a knob of an add-on that is off changes nothing
        if name == "trust_region_radius" and "trust_region" not in addons_used:
            continue
        if values[name] != paper[name]:
            out[name] = (values[name], paper[name])
    return out


def reconfigure(learner: ACIL, algorithm: str, settings: Mapping[str, Any]) -> None:
    """Live settings for a running ACIL: the config at its next cycle boundary, add-on knobs at once.

    The add-on set itself and the features are fixed for a learner's life (ValueError).
    """
    values = resolve(settings)
    running = [addon.name for addon in learner.addons]
    if [addon.name for addon in make_addons(list(values["robust_addons"]))] != running:
        raise ValueError(f"robust_addons cannot change while learning (running: {running})")
    learner.update_config(_config(algorithm, settings, values))
    for addon in learner.addons:
        addon.set_options(float(values["min_gain"]), float(values["trust_region_radius"]))
