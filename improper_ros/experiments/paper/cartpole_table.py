"""The paper's cartpole table (appendix 'Cartpole Experiments'), reproduced in-process.

Base controllers K1 = K_opt + Delta and K2 = K_opt - Delta, with K_opt from the
DARE on the linearised pybullet cartpole and one seeded perturbation Delta for
the whole table: by default the paper's absolute N(0, std^2) draw at the
operating point the rule of delta_rule.py picks, or the harsh relative one
(cartpole_operating_points.py has both and why). Each row runs the same
`trials` initial states for up to `max_steps` steps and reports the mean
number of steps before a fall (capped at max_steps) and the number of falls. The `learned` row is the
mixture a learner (SPGE or ACIL) found online, starting from pi(K1) = 0.9, and
evaluated frozen. PAPER_TABLE_VALUES are the paper's own numbers (its K_conv
row is the mixture its SPGE learned), for a column labelled as such.

The corner scenario {K_opt, K_opt + Delta} starts from pi(K_opt) = 0.2: the
best mixture is the corner K_opt, and the learner must end at pi(K_opt) >= 0.9.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from tqdm import tqdm

from improper_ros.core.baselines import FixedMixture
from improper_ros.core.learner import Learner
from improper_ros.core.learners import make_learner as make_named_learner
from improper_ros.core.spge import PAPER_CARTPOLE_GRADIENT_NORM
from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv
from improper_ros.experiments.paper.cartpole_operating_points import (
    OPERATING_POINTS,
    PAPER_DELTA,
    PAPER_STD,
    Delta,
)
from improper_ros.experiments.paper.envs import CartpoleControlledEnv
from improper_ros.experiments.paper.rollout import UniformStream, run_rollout
from improper_ros.policies.lqr import (
    PERTURBATIONS,
    closed_loop_spectral_radius,
    linearised_model,
    lqr_gain,
    perturb_gain,
)

LEARNERS = ("spge", "spge-paper", "nac", "ac")
# initial states of the evaluation trials are seeded apart from the learning episodes,
# so every row of the table sees the same 100 starts and learning never sees them
EVALUATION_SEED_BASE = 1_000_000
# the appendix table ("mean number of rounds before the pendulum falls ^ 500", "# trials out of 100 in
# which the pendulum falls"); K_opt's row is its text: "the pole does not fall over 100 trials"
PAPER_TABLE_VALUES: dict[str, dict[str, Any]] = {
    "K1": {"mean_steps": 403, "falls": 38},
    "K2": {"mean_steps": 355, "falls": 46},
    "learned": {"mean_steps": 465, "falls": 8, "probabilities": [0.53, 0.47]},
    "K_opt": {"mean_steps": None, "falls": 0},
}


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


def design_gains(env: CartpoleEnv, delta: Delta) -> dict[str, np.ndarray]:
    """K_opt from the DARE on env's own linearised model, and K_opt +/- delta."""
    model = linearised_model(env.model(), env.config.dt)
    optimal = lqr_gain(model, env.q, env.r)
    return {
        "K_opt": optimal,
        "K1": perturb_gain(optimal, delta.perturbation, delta.scale, +1, delta.seed),
        "K2": perturb_gain(optimal, delta.perturbation, delta.scale, -1, delta.seed),
    }


def evaluate_mixture(
    env: CartpoleEnv,
    gains: list[np.ndarray],
    probabilities: np.ndarray,
    trials: int,
    seed: int = 0,
    label: str = "",
    progress: bool = True,
) -> dict[str, float | int]:
    """Mean steps upright (capped at env's max_steps) and falls over `trials` starts.

    The controller of every step is drawn afresh from `probabilities` (the
    paper's ergodic mixture); trial t always starts from the same state.
    """
    controlled = CartpoleControlledEnv(gains, env, seed, start_seed=lambda trial: EVALUATION_SEED_BASE + trial)
    mixture = FixedMixture(probabilities, len(gains))
    with tqdm(total=trials * env.config.max_steps, desc=label or "evaluate", disable=not progress,
              leave=False) as bar:
        rollout = run_rollout(controlled, mixture, UniformStream(seed), episodes=trials, progress=bar.update)
    return {"mean_steps": float(np.mean(rollout.episode_lengths)), "falls": int(sum(rollout.terminated))}


def make_learner(
    name: str, theta_init: list[float], seed: int, spge_rollout_length: int | None = None
) -> Learner:
    """The learner for the table: SPGE (fast or paper settings) or ACIL (nac / ac).

    spge_rollout_length replaces fast()'s lt for "spge" (None keeps it).
    """
    if name in ("spge", "spge-paper"):
        variant = "paper" if name == "spge-paper" else "robust"
        gradient_norm = PAPER_CARTPOLE_GRADIENT_NORM if name == "spge-paper" else None
        rollout_length = spge_rollout_length if name == "spge" else None
        return make_named_learner("spge", len(theta_init), 4, {
            "variant": variant, "theta_init": theta_init, "seed": seed, "spge_gradient_norm": gradient_norm,
            "spge_rollout_length": rollout_length})
    # quadratic features make the critic exact for a linear system under linear gains;
    # feature_scale roughly the state's range near upright
    return make_named_learner(name, len(theta_init), 4, {"feature_scale": 0.1, "discount": 0.95,
                                                         "theta_init": theta_init, "seed": seed})


def learn_mixture(
    env: CartpoleEnv,
    gains: list[np.ndarray],
    learner: Learner,
    steps: int,
    seed: int = 0,
    progress: bool = True,
) -> dict[str, Any]:
    """Run the learner online for `steps` simulator steps, resetting on falls, at
    the step limit, and whenever the learner wants a restart (SPGE: a fresh rollout from s_0 ~ mu).

    The first episode starts from env.reset(seed=seed), later ones from env's own generator.
    """
    controlled = CartpoleControlledEnv(gains, env, seed, start_seed=lambda episode: seed if episode == 0 else None)
    with tqdm(total=steps, desc="learn", disable=not progress, leave=False) as bar:
        run_rollout(controlled, learner, UniformStream(seed), steps=steps,
                    restarts=np.random.default_rng(seed + 13), record_every=1000, progress=bar.update)
    return {
        "episodes": controlled.episode,
        "steps": steps,
        "probabilities": learner.output_probabilities().tolist(),
    }


def learn_continuing(
    env: CartpoleEnv,
    gains: list[np.ndarray],
    learner: Learner,
    steps: int,
    seed: int = 0,
    progress: bool = True,
) -> dict[str, Any]:
    """The in-process twin of `improper-ros demo cartpole`: what its ROS graph computes.

    env must be fresh from CartpoleEnv(..., seed=sim_seed), as cartpole_sim
    builds it; its first reset() is the sim's s_0. Per step, as the mixer does
    per state: pi from the learner renormalised over the (all fresh)
    controllers, one default_rng(seed).random() draw through mixture.sample,
    u = -K x of the chosen controller (lqr_controller), one env step, and the
    transition with done = fell or truncated and truncated (the sim's `done`
    and `truncated` flags) for the learner. Nothing is reset for the learner: after a done step the sim starts
    the next episode itself and SPGE's next rollout starts wherever the last
    stopped (a continuing learner: restarts are not honoured). This assumes the
    mixer has step t's reward and done before it samples for state t+1, which is
    what cartpole_sim publishes first.

    Returns the per-step selections, done flags and theta after each step, and
    the final probabilities.
    """
    controlled = CartpoleControlledEnv(gains, env, seed, start_seed=lambda episode: None)
    with tqdm(total=steps, desc="twin", disable=not progress, leave=False) as bar:
        rollout = run_rollout(controlled, learner, UniformStream(seed), steps=steps, record_every=1000,
                              restrict_to=np.ones(len(gains), dtype=bool), progress=bar.update, record_thetas=True)
    dones = np.zeros(steps, dtype=bool)
    dones[np.cumsum(rollout.episode_lengths, dtype=np.int64) - 1] = True
    return {
        "steps": steps,
        "selected": rollout.selected,
        "dones": dones,
        "thetas": rollout.thetas,
        "probabilities": learner.output_probabilities().tolist(),
    }


def _env(config: CartpoleExperimentConfig) -> CartpoleEnv:
    return CartpoleEnv(CartpoleConfig(urdf=config.urdf, max_steps=config.max_steps))


def theta_for(probability: float) -> list[float]:
    """theta with softmax(theta)[0] = probability over two controllers."""
    return [math.log(probability / (1.0 - probability)), 0.0]


def _learner(config: CartpoleExperimentConfig, theta_init: list[float]) -> Learner:
    return make_learner(config.learner, theta_init, config.seed, config.spge_rollout_length)


def _learner_settings(config: CartpoleExperimentConfig) -> dict[str, Any]:
    return {"spge_rollout_length": config.spge_rollout_length} if config.learner == "spge" else {}


def run_table(config: CartpoleExperimentConfig, progress: bool = True) -> dict[str, Any]:
    """The table: K1, K2, the learned mixture of {K1, K2}, and K_opt."""
    config.validate()
    with _env(config) as env:
        gains = design_gains(env, config.delta())
        pair = [gains["K1"], gains["K2"]]
        learner = _learner(config, theta_for(config.initial_probability))
        learning = learn_mixture(env, pair, learner, config.learning_steps, config.seed, progress)
        learned = np.array(learning.pop("probabilities"))

        def row(row_gains: list[np.ndarray], probs: np.ndarray, label: str) -> dict[str, Any]:
            return evaluate_mixture(
                env, row_gains, probs, config.trials, config.seed, label, progress
            )

        model = linearised_model(env.model(), env.config.dt)
        result: dict[str, Any] = {
            "K1": row([gains["K1"]], np.ones(1), "K1"),
            "K2": row([gains["K2"]], np.ones(1), "K2"),
            "learned": {**row(pair, learned, "learned"), "probabilities": learned.tolist()},
            "K_opt": row([gains["K_opt"]], np.ones(1), "K_opt"),
            "learning": {"algorithm": config.learner, **learning, **_learner_settings(config)},
            "setup": {
                "operating_point": config.operating_point(),
                "gains": {name: gain.tolist() for name, gain in gains.items()},
                "spectral_radius": {
                    name: closed_loop_spectral_radius(model, gain) for name, gain in gains.items()
                },
                "perturbation": config.perturbation,
                "perturbation_scale": config.perturbation_scale,
                "perturbation_seed": config.perturbation_seed,
                "paper_delta_std": PAPER_STD,
                "trials": config.trials,
                "max_steps": config.max_steps,
                "initial_probability_K1": config.initial_probability,
                "urdf": config.urdf,
            },
            "paper_values": PAPER_TABLE_VALUES,
        }
    return result


def run_corner(config: CartpoleExperimentConfig, progress: bool = True) -> dict[str, Any]:
    """{K_opt, K_opt + Delta} from pi(K_opt) = 0.2; success means pi(K_opt) >= 0.9."""
    config.validate()
    with _env(config) as env:
        gains = design_gains(env, config.delta())
        pair = [gains["K_opt"], gains["K1"]]
        learner = _learner(config, theta_for(0.2))
        learning = learn_mixture(env, pair, learner, config.corner_learning_steps, config.seed, progress)
    probabilities = learning.pop("probabilities")
    return {
        "controllers": ["K_opt", "K1"],
        "initial_probability_K_opt": 0.2,
        "probabilities": probabilities,
        "success": probabilities[0] >= 0.9,
        "operating_point": config.operating_point(),
        "learning": {"algorithm": config.learner, **learning, **_learner_settings(config)},
    }


def format_table(result: dict[str, Any]) -> str:
    """The table as text, in the paper's columns, with the paper's values beside."""
    learned = result["learned"]["probabilities"]
    paper = result.get("paper_values", PAPER_TABLE_VALUES)
    label = f"learned ({learned[0]:.2f}, {learned[1]:.2f})"
    setup = result["setup"]
    lines = [
        f"operating point {setup.get('operating_point', 'custom')}: {setup.get('perturbation', 'relative')} Delta, "
        f"scale {setup['perturbation_scale']:g}, seed {setup['perturbation_seed']}; "
        f"{setup['trials']} trials of <= {setup['max_steps']} steps",
        f"{'controller':<24}{'mean steps upright':>20}{'falls':>8}   paper's values: mean rounds, falls of 100",
    ]
    for key, name in (("K1", "K1 = K_opt + Delta"), ("K2", "K2 = K_opt - Delta"),
                      ("learned", label), ("K_opt", "K_opt")):
        theirs = paper[key]
        mean = "-" if theirs["mean_steps"] is None else f"{theirs['mean_steps']}"
        lines.append(f"{name:<24}{result[key]['mean_steps']:>20.1f}{result[key]['falls']:>8d}"
                     f"   {mean:>6}, {theirs['falls']}")
    learning = result["learning"]
    lines.append(
        f"learned online by {learning['algorithm']} in {learning['steps']} steps "
        f"({learning['episodes']} episodes)"
    )
    return "\n".join(lines)
