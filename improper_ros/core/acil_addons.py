"""The robust variant's add-ons to ACIL: small named transformations of one step each (optax-style).

core.acil.ACIL runs the paper's Alg. 2-3 and passes its intermediate results through the
add-ons it was built with, at five named points: the critic's step direction, the critic batch
just used, the rows the actor scores, the actor's TD errors and the actor's theta step. Every
point is the identity in Addon, so an ACIL with no add-ons is the paper's algorithm, and each
add-on below can be switched on alone. None moves the actor's fixed point (E[E_w psi] = 0).

- nlms: the critic's step divided by the batch's mean ||phi(s)||^2 (normalised LMS), so a
  growing queue cannot make the critic diverge: the step is scale-free in phi.
- td_standardise: the actor's TD errors centred and divided by their batch standard deviation:
  alpha becomes a step in theta-space whatever the reward's scale, and the centring is a baseline.
- whole_cycle: the actor also scores the critic phase's T_c * H transitions (drawn from the same
  pi), with the w reached at the end of the cycle: more samples per actor step for free; w being
  fitted on part of them is a small bias.
- kesten: per-coordinate sign-agreement gains (Kesten's rule, two-sided so it can track, as in
  Rprop): theta_m's step is multiplied by a gain in [min_gain, 1], times `up` when two
  consecutive steps move theta_m the same way (far from the optimum, or the optimum moved) and
  times `down` when they disagree (noise around the optimum).
- trust_region: no coordinate of theta moves more than `radius` per actor step. The natural step
  can reach alpha/lambda when pi is skewed, and one jump into an unstable mixture builds a backlog
  that takes thousands of slots to drain.
- quadratic: a choice of critic features, phi(s) = [x_i x_j, x, 1] with x = s / feature_scale
  (exact for the value of a linear system under linear gains, and able to represent a convex
  backlog cost); it has no hook here, core.acil_variants resolves it into `features`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from improper_ros.core.rows import decode_rows, encode_rows

ADDON_NAMES = ("nlms", "td_standardise", "whole_cycle", "kesten", "trust_region", "quadratic")


class Addon:
    """The identity at every point; an add-on overrides the points it changes."""

    name = ""

    def critic_direction(self, direction: np.ndarray, phi: np.ndarray) -> np.ndarray:
        """(1/H) sum E_w phi(s) of a critic batch, before beta multiplies it."""
        return direction

    def critic_rows_done(self, rows: list[tuple]) -> None:
        """The critic batch just used (rows: s, m, r, s', p, done)."""

    def actor_rows(self, rows: list[tuple]) -> list[tuple]:
        """The transitions the actor step scores (the actor phase's B)."""
        return rows

    def actor_td(self, td: np.ndarray) -> np.ndarray:
        """The TD errors E_w of the scored rows."""
        return td

    def actor_step(self, step: np.ndarray) -> np.ndarray:
        """theta_{t+1} - theta_t."""
        return step

    def resize(self, num_controllers: int) -> None:
        """The controller set changed size (state per controller starts afresh)."""

    def set_options(self, min_gain: float, trust_region_radius: float) -> None:
        """New values of the add-ons' own knobs (each add-on takes the ones it has)."""

    def pending(self) -> int:
        """Transitions this add-on holds for a later step."""
        return 0

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore state_dict()."""


class NLMSCritic(Addon):
    name = "nlms"

    def critic_direction(self, direction: np.ndarray, phi: np.ndarray) -> np.ndarray:
        return direction / (np.mean(np.einsum("ij,ij->i", phi, phi)) + 1e-8)


class TDStandardiser(Addon):
    name = "td_standardise"

    def actor_td(self, td: np.ndarray) -> np.ndarray:
        return (td - td.mean()) / (td.std() + 1e-8)


class WholeCycleScoring(Addon):
    name = "whole_cycle"

    def __init__(self) -> None:
        self._critic_rows: list[tuple] = []

    def critic_rows_done(self, rows: list[tuple]) -> None:
        self._critic_rows.extend(rows)

    def actor_rows(self, rows: list[tuple]) -> list[tuple]:
        scored, self._critic_rows = self._critic_rows + rows, []
        return scored

    def resize(self, num_controllers: int) -> None:
        self._critic_rows = []

    def pending(self) -> int:
        return len(self._critic_rows)

    def state_dict(self) -> dict[str, Any]:
        return {"rows": encode_rows(self._critic_rows)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self._critic_rows = decode_rows(state.get("rows", []))


class KestenGain(Addon):
    """Under pure noise log(gain) drifts down by 0.5 (log 1.2 + log 0.6) = -0.16 per step, so the
    mixture averages ~6-15 noisy steps before it settles; a steady signal (steps agreeing about 3
    times in 4) keeps the gain up, which a corner such as LQF's needs. bench/acil_ablation.py
    measures what this add-on buys (the down factor was 0.7 before: half as fast into the band
    at (0.4, 0.4), as fast into the LQF corner)."""

    name = "kesten"

    def __init__(self, min_gain: float = 0.005, up: float = 1.2, down: float = 0.6) -> None:
        if not 0.0 < min_gain <= 1.0:
            raise ValueError(f"min_gain must be in (0, 1], got {min_gain!r}")
        self.min_gain, self.up, self.down = min_gain, up, down
        self.gain = np.ones(0)
        self.last_step = np.zeros(0)

    def set_options(self, min_gain: float, trust_region_radius: float) -> None:
        self.min_gain = min_gain

    def actor_step(self, step: np.ndarray) -> np.ndarray:
        if self.gain.size != step.size:
            self.resize(step.size)
        agreement = np.sign(step * self.last_step)
        factor = np.where(agreement > 0, self.up, np.where(agreement < 0, self.down, 1.0))
        self.gain = np.clip(self.gain * factor, self.min_gain, 1.0)
        self.last_step = step
        return self.gain * step

    def resize(self, num_controllers: int) -> None:
        self.gain, self.last_step = np.ones(num_controllers), np.zeros(num_controllers)

    def state_dict(self) -> dict[str, Any]:
        return {"gain": self.gain.tolist(), "last_step": self.last_step.tolist()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state.get("gain"):
            self.gain = np.asarray(state["gain"], dtype=float)
            self.last_step = np.asarray(state["last_step"], dtype=float)


class TrustRegion(Addon):
    name = "trust_region"

    def __init__(self, radius: float = 0.15) -> None:
        if not (np.isfinite(radius) and radius > 0):
            raise ValueError(f"trust_region_radius must be positive, got {radius!r}")
        self.radius = radius

    def set_options(self, min_gain: float, trust_region_radius: float) -> None:
        self.radius = trust_region_radius

    def actor_step(self, step: np.ndarray) -> np.ndarray:
        size = np.abs(step).max()
        return step * (self.radius / size) if size > self.radius else step


def make_addons(names: list[str] | tuple[str, ...], min_gain: float = 0.005,
                trust_region_radius: float = 0.15) -> list[Addon]:
    """The hooked add-ons among `names`, in the one order they compose in (kesten before trust_region)."""
    unknown = sorted(set(names) - set(ADDON_NAMES))
    if unknown:
        raise ValueError(f"unknown robust_addons {unknown}; expected some of {', '.join(ADDON_NAMES)}")
    built = {
        "nlms": NLMSCritic, "td_standardise": TDStandardiser, "whole_cycle": WholeCycleScoring,
        "kesten": lambda: KestenGain(min_gain), "trust_region": lambda: TrustRegion(trust_region_radius),
    }
    return [built[name]() for name in ADDON_NAMES if name in names and name in built]
