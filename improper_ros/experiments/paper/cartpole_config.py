"""What defines one cartpole table (cartpole_table.run_table): Delta, the learner, trials and lengths.

Apart from the table's code so that a command line can offer these settings without loading the
simulator (pybullet prints a banner when it is imported).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from improper_ros.experiments.paper.cartpole_operating_points import OPERATING_POINTS, PAPER_DELTA, Delta
from improper_ros.policies.lqr import PERTURBATIONS

LEARNERS = ("spge", "spge-paper", "nac", "ac")


@dataclass
class CartpoleExperimentConfig:
    """Everything that defines one table; the defaults are the paper operating point (`at("paper")`)."""

    urdf: str = "gym"
    perturbation: str = PAPER_DELTA.perturbation
    perturbation_scale: float = PAPER_DELTA.scale
    perturbation_seed: int = PAPER_DELTA.seed
    spge_rollout_length: int = OPERATING_POINTS["paper"].spge_rollout_length  # lt of learner "spge"
    trials: int = 100
    max_steps: int = 500
    learner: str = "spge"
    learning_steps: int = 150_000
    # the corner from pi(K_opt) = 0.2 at the paper point: 150,000 steps reach ~0.45, 500,000 reach
    # 0.91-0.99 (seeds 0-3)
    corner_learning_steps: int = 500_000
    initial_probability: float = 0.9
    seed: int = 0

    @classmethod
    def at(cls, point: str, **overrides: Any) -> CartpoleExperimentConfig:
        """The config of a named operating point ("paper" or "harsh") with overrides."""
        if point not in OPERATING_POINTS:
            raise ValueError(f"operating point must be one of {tuple(OPERATING_POINTS)}, got {point!r}")
        chosen = OPERATING_POINTS[point]
        settings: dict[str, Any] = {
            "perturbation": chosen.delta.perturbation, "perturbation_scale": chosen.delta.scale,
            "perturbation_seed": chosen.delta.seed, "spge_rollout_length": chosen.spge_rollout_length,
        }
        settings.update(overrides)
        return cls(**settings)

    def operating_point(self) -> str:
        """The name of the operating point these settings are, or "custom"."""
        for name, point in OPERATING_POINTS.items():
            if point.delta == self.delta() and point.spge_rollout_length == self.spge_rollout_length:
                return name
        return "custom"

    def validate(self) -> None:
        if self.learner not in LEARNERS:
            raise ValueError(f"learner must be one of {LEARNERS}, got {self.learner!r}")
        if self.trials < 1 or self.max_steps < 1 or self.learning_steps < 0 or self.corner_learning_steps < 0:
            raise ValueError("trials and max_steps must be >= 1, learning_steps and corner_learning_steps >= 0")
        if self.spge_rollout_length < 0:
            raise ValueError("spge_rollout_length must be >= 0")
        if not 0.0 < self.initial_probability < 1.0:
            raise ValueError("initial_probability must be in (0, 1)")
        if self.perturbation not in PERTURBATIONS:
            raise ValueError(f"perturbation must be one of {PERTURBATIONS}, got {self.perturbation!r}")
        if self.perturbation_scale < 0.0:
            raise ValueError("perturbation_scale must be >= 0")

    def delta(self) -> Delta:
        return Delta(self.perturbation, self.perturbation_scale, self.perturbation_seed)
