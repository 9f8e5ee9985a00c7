"""experiments/robot/twin.learned_from_checkpoint: the answer of the learner in a checkpoint the mixer wrote with a
course's shipped configuration (what bench/robot_learning_ros.py reports as the learned mixture); a checkpoint of
other controllers, or none, is a ValueError naming it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from improper_ros.api.learn import make_learner
from improper_ros.core.checkpoint import save_checkpoint
from improper_ros.core.mixer_core import MixerCore
from improper_ros.experiments.robot.twin import (
    followers_of,
    learned_from_checkpoint,
    learner_settings_of,
    shipped_config,
)


def test_the_answer_in_the_checkpoint_is_the_learners(tmp_path: Path) -> None:
    config = shipped_config("chicane")
    names = [spec.name for spec in followers_of(config)]
    learner = make_learner(learner_settings_of(config), len(names), 5)
    rng = np.random.default_rng(0)
    for _ in range(15 * 500 + 30):  # every mixture of the grid has played a block: the answer is the leader
        state = rng.random(5)
        learner.observe(state, 0, -float(np.sum(learner.probabilities() * [0.3, 0.05, 0.1])), state)
    answer = learner.output_probabilities()
    assert not np.allclose(answer, 1 / 3)
    core = MixerCore(names, learner)
    path = tmp_path / "mixer.json"
    save_checkpoint(path, core.checkpoint("halving"))
    assert learned_from_checkpoint("chicane", path) == pytest.approx(answer.tolist())
    with pytest.raises(ValueError, match="no checkpoint"):
        learned_from_checkpoint("chicane", tmp_path / "absent.json")
    other = tmp_path / "other.json"
    save_checkpoint(other, MixerCore(["a", "b", "c"], learner).checkpoint("halving"))
    with pytest.raises(ValueError):
        learned_from_checkpoint("chicane", other)
