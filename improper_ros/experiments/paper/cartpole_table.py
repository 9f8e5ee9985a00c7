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
from typing import Any

import numpy as np
from tqdm import tqdm

from improper_ros.core.baselines import FixedMixture
from improper_ros.core.learner import Learner
from improper_ros.core.learners import make_learner as make_named_learner
from improper_ros.core.rollout import UniformStream, run_rollout
from improper_ros.core.spge import PAPER_CARTPOLE_GRADIENT_NORM
from improper_ros.envs.cartpole import CartpoleConfig, CartpoleEnv
from improper_ros.envs.controlled import CartpoleControlledEnv
from improper_ros.experiments.paper.cartpole_config import CartpoleExperimentConfig
from improper_ros.experiments.paper.cartpole_operating_points import PAPER_STD, Delta
from improper_ros.policies.lqr import (
    closed_loop_spectral_radius,
    linearised_model,
    lqr_gain,
    perturb_gain,
)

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
    lengths, terminated = evaluation_episodes(env, gains, probabilities, 0, trials, seed, label, progress)
    return {"mean_steps": float(np.mean(lengths)), "falls": int(sum(terminated))}


def evaluation_episodes(env: CartpoleEnv, gains: list[np.ndarray], probabilities: np.ndarray, first: int,
                        count: int, seed: int = 0, label: str = "", progress: bool = False,
                        ) -> tuple[list[int], list[bool]]:
    """Steps upright and whether it fell, in each of trials first .. first + count - 1 (evaluate_mixture's
    trial t starts from CartpoleEnv.reset(seed=EVALUATION_SEED_BASE + t)).

    Every step's controller is drawn from one stream (seeded `seed`) over these episodes, so episodes of a
    mixture are those of evaluate_mixture only from trial 0 on; a single gain draws nothing that matters.
    """
    controlled = CartpoleControlledEnv(gains, env, seed,
                                       start_seed=lambda trial: EVALUATION_SEED_BASE + first + trial)
    mixture = FixedMixture(probabilities, len(gains))
    with tqdm(total=count * env.config.max_steps, desc=label or "evaluate", disable=not progress,
              leave=False) as bar:
        rollout = run_rollout(controlled, mixture, UniformStream(seed), episodes=count, progress=bar.update)
    return [int(n) for n in rollout.episode_lengths], [bool(t) for t in rollout.terminated]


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


def table_env(config: CartpoleExperimentConfig) -> CartpoleEnv:
    return CartpoleEnv(CartpoleConfig(urdf=config.urdf, max_steps=config.max_steps))


def theta_for(probability: float) -> list[float]:
    """theta with softmax(theta)[0] = probability over two controllers."""
    return [math.log(probability / (1.0 - probability)), 0.0]


def table_learner(config: CartpoleExperimentConfig, theta_init: list[float]) -> Learner:
    return make_learner(config.learner, theta_init, config.seed, config.spge_rollout_length)


def _learner_settings(config: CartpoleExperimentConfig) -> dict[str, Any]:
    return {"spge_rollout_length": config.spge_rollout_length} if config.learner == "spge" else {}


ROW_GAINS = {"K1": ("K1",), "K2": ("K2",), "learned": ("K1", "K2"), "K_opt": ("K_opt",)}  # the table's rows


def run_table(config: CartpoleExperimentConfig, progress: bool = True) -> dict[str, Any]:
    """The table: K1, K2, the learned mixture of {K1, K2}, and K_opt."""
    config.validate()
    with table_env(config) as env:
        gains = design_gains(env, config.delta())
        learner = table_learner(config, theta_for(config.initial_probability))
        learning = learn_mixture(env, [gains["K1"], gains["K2"]], learner, config.learning_steps, config.seed,
                                 progress)
        learned = np.array(learning.pop("probabilities"))

        def row(name: str) -> dict[str, Any]:
            probs = learned if name == "learned" else np.ones(1)
            return evaluate_mixture(env, [gains[g] for g in ROW_GAINS[name]], probs, config.trials, config.seed,
                                    name, progress)

        result: dict[str, Any] = {
            "K1": row("K1"),
            "K2": row("K2"),
            "learned": {**row("learned"), "probabilities": learned.tolist()},
            "K_opt": row("K_opt"),
            "learning": learning_result(config, learning),
            "setup": table_setup(config, env, gains),
            "paper_values": PAPER_TABLE_VALUES,
        }
    return result


def table_setup(config: CartpoleExperimentConfig, env: CartpoleEnv, gains: dict[str, np.ndarray]) -> dict[str, Any]:
    """What the table's numbers stand on: the operating point, the gains and their closed-loop spectral radii."""
    model = linearised_model(env.model(), env.config.dt)
    return {
        "operating_point": config.operating_point(),
        "gains": {name: gain.tolist() for name, gain in gains.items()},
        "spectral_radius": {name: closed_loop_spectral_radius(model, gain) for name, gain in gains.items()},
        "perturbation": config.perturbation,
        "perturbation_scale": config.perturbation_scale,
        "perturbation_seed": config.perturbation_seed,
        "paper_delta_std": PAPER_STD,
        "trials": config.trials,
        "max_steps": config.max_steps,
        "initial_probability_K1": config.initial_probability,
        "urdf": config.urdf,
    }


def learning_result(config: CartpoleExperimentConfig, learning: dict[str, Any]) -> dict[str, Any]:
    """The table's "learning" entry from learn_mixture's answer (without its probabilities)."""
    return {"algorithm": config.learner, **learning, **_learner_settings(config)}


def run_corner(config: CartpoleExperimentConfig, progress: bool = True) -> dict[str, Any]:
    """{K_opt, K_opt + Delta} from pi(K_opt) = 0.2; success means pi(K_opt) >= 0.9."""
    config.validate()
    with table_env(config) as env:
        gains = design_gains(env, config.delta())
        pair = [gains["K_opt"], gains["K1"]]
        learner = table_learner(config, theta_for(0.2))
        learning = learn_mixture(env, pair, learner, config.corner_learning_steps, config.seed, progress)
    probabilities = learning.pop("probabilities")
    return {
        "controllers": ["K_opt", "K1"],
        "initial_probability_K_opt": 0.2,
        "probabilities": probabilities,
        "success": probabilities[0] >= 0.9,
        "operating_point": config.operating_point(),
        "learning": learning_result(config, learning),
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
