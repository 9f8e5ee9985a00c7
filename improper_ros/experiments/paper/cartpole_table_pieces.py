"""The cartpole table (cartpole_table.run_table) in tasks of the size of a paper trial, for the trial engine.

learning  the learner's online run at one operating point, with the table's setup
episodes  evaluation episodes first .. first + count - 1 of one row. K1, K2 and K_opt each hold one gain,
          so their episodes split into chunks of EPISODE_CHUNK; the learned row draws every step's
          controller from one stream over all its episodes, so it is one task, after the learning
table     the pieces joined: run_table's result (test_cartpole_table_in_pieces_is_run_table)

Each piece builds its own simulator: every episode starts from a seeded reset, so where it runs changes
nothing.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from improper_ros.experiments.paper.cartpole_config import CartpoleExperimentConfig
from improper_ros.experiments.paper.cartpole_table import (
    PAPER_TABLE_VALUES,
    ROW_GAINS,
    design_gains,
    evaluation_episodes,
    learn_mixture,
    learning_result,
    table_env,
    table_learner,
    table_setup,
    theta_for,
)

EPISODE_CHUNK = 25
SINGLE_GAIN_ROWS = ("K1", "K2", "K_opt")


def config_at(point: str, trials: int, learning_steps: int, max_steps: int, seed: int) -> CartpoleExperimentConfig:
    config = CartpoleExperimentConfig.at(point, trials=trials, learning_steps=learning_steps, max_steps=max_steps,
                                         seed=seed)
    config.validate()
    return config


def learning(point: str, trials: int, learning_steps: int, max_steps: int, seed: int) -> dict[str, Any]:
    """The learned mixture's probabilities, the table's "learning" entry and its setup."""
    config = config_at(point, trials, learning_steps, max_steps, seed)
    with table_env(config) as env:
        gains = design_gains(env, config.delta())
        learner = table_learner(config, theta_for(config.initial_probability))
        learned = learn_mixture(env, [gains["K1"], gains["K2"]], learner, config.learning_steps, config.seed,
                                progress=False)
        probabilities = learned.pop("probabilities")
        return {"probabilities": probabilities, "learning": learning_result(config, learned),
                "setup": table_setup(config, env, gains)}


def episodes(point: str, trials: int, learning_steps: int, max_steps: int, seed: int, row: str, first: int,
             count: int, probabilities: list[float] | None = None) -> dict[str, list]:
    """Steps upright and falls of `row`'s episodes first .. first + count - 1 (the learned row: from 0, all)."""
    config = config_at(point, trials, learning_steps, max_steps, seed)
    with table_env(config) as env:
        gains = design_gains(env, config.delta())
        probs = np.ones(1) if probabilities is None else np.asarray(probabilities)
        lengths, terminated = evaluation_episodes(env, [gains[g] for g in ROW_GAINS[row]], probs, first, count,
                                                  config.seed)
    return {"lengths": lengths, "terminated": terminated}


def chunks(trials: int) -> list[tuple[int, int]]:
    """(first, count) of each chunk of a single-gain row's episodes."""
    return [(first, min(EPISODE_CHUNK, trials - first)) for first in range(0, trials, EPISODE_CHUNK)]


def table(learned: dict[str, Any], rows: dict[str, list[dict[str, list]]]) -> dict[str, Any]:
    """run_table's result from the learning and each row's episodes (its chunks in order)."""
    def row(name: str) -> dict[str, Any]:
        lengths = [n for part in rows[name] for n in part["lengths"]]
        terminated = [t for part in rows[name] for t in part["terminated"]]
        return {"mean_steps": float(np.mean(lengths)), "falls": int(sum(terminated))}

    return {"K1": row("K1"), "K2": row("K2"),
            "learned": {**row("learned"), "probabilities": learned["probabilities"]},
            "K_opt": row("K_opt"), "learning": learned["learning"], "setup": learned["setup"],
            "paper_values": PAPER_TABLE_VALUES}
