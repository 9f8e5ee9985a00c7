"""A checkpoint is checked whole (schema, types, lengths, finiteness, ranges) before it is used.

In-process, through the function the mixer node calls at start-up (read_checkpoint_or_start_fresh)
and through every learner's load_state_dict: a malformed file of ours is moved aside with one WARN
naming it and the reason, and the next start meets nothing (no restart loop); a file the mixer did
not write is refused and left as it was; a failed load leaves the learner exactly as it was; and
sample() refuses NaN probabilities instead of picking the last controller. The same cases go
through the real node in test_mixer_node_survives_malformed_checkpoints.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from checkpoint_cases import CONTROLLERS, FOREIGN_CASES, MISMATCH_CASES, OURS_CASES, fingerprint, valid_checkpoint

from improper_ros.core.acil_variants import build_acil
from improper_ros.core.baselines import Exp3, FixedMixture
from improper_ros.core.blocks import Blocks, BlocksConfig
from improper_ros.core.checkpoint import load_checkpoint
from improper_ros.core.mixer_core import MixerCore
from improper_ros.core.mixture import sample
from improper_ros.core.spge import SPGE, SPGEConfig
from improper_ros.nodes.checked_parameters import StartupParameterError
from improper_ros.nodes.checkpoint_restore import read_checkpoint_or_start_fresh, restore_failed


class Log:
    def __init__(self) -> None:
        self.warnings: list[str] = []
        self.infos: list[str] = []

    def warn(self, line: str) -> None:
        self.warnings.append(line)

    def info(self, line: str) -> None:
        self.infos.append(line)


def test_a_valid_checkpoint_is_returned_untouched(tmp_path: Path) -> None:
    path = tmp_path / "mixer.json"
    valid_checkpoint(path)
    before = fingerprint(path)
    log = Log()
    payload = read_checkpoint_or_start_fresh(str(path), CONTROLLERS, "nac", log)
    assert payload is not None and payload["controllers"] == CONTROLLERS
    assert log.warnings == [] and fingerprint(path) == before


@pytest.mark.parametrize("case", sorted(OURS_CASES))
def test_a_malformed_checkpoint_of_ours_is_moved_aside_once(tmp_path: Path, case: str) -> None:
    path = tmp_path / "mixer.json"
    OURS_CASES[case](path)
    before = fingerprint(path)
    log = Log()
    assert read_checkpoint_or_start_fresh(str(path), CONTROLLERS, "nac", log) is None
    kind = "mismatch" if case in MISMATCH_CASES else "invalid"
    aside = tmp_path / f"mixer.json.{kind}-0"
    assert len(log.warnings) == 1 and str(path) in log.warnings[0] and f"kept as {aside}" in log.warnings[0]
    assert not path.exists() and fingerprint(aside) == before, "moved aside byte for byte"
    again = Log()
    assert read_checkpoint_or_start_fresh(str(path), CONTROLLERS, "nac", again) is None
    assert again.warnings == [], "the next start meets nothing: no restart loop"
    assert sorted(p.name for p in tmp_path.iterdir()) == [aside.name]


@pytest.mark.parametrize("case", sorted(FOREIGN_CASES))
def test_a_path_the_mixer_did_not_write_is_refused_and_left_alone(tmp_path: Path, case: str) -> None:
    path = tmp_path / "mine"
    FOREIGN_CASES[case](path)
    before = fingerprint(path)
    with pytest.raises(StartupParameterError, match="checkpoint_path") as refused:
        read_checkpoint_or_start_fresh(str(path), CONTROLLERS, "nac", Log())
    assert "\n" not in str(refused.value)
    assert fingerprint(path) == before and sorted(p.name for p in tmp_path.iterdir()) == ["mine"]


def test_without_learned_controllers_only_the_path_is_checked(tmp_path: Path) -> None:
    path = tmp_path / "mixer.json"
    OURS_CASES["NaN theta"](path)
    before = fingerprint(path)
    assert read_checkpoint_or_start_fresh(str(path), None, "nac", Log()) is None
    assert fingerprint(path) == before, "a mux-only mixer leaves the learning's file alone"
    (tmp_path / "folder").mkdir()
    with pytest.raises(StartupParameterError, match="is a directory"):
        read_checkpoint_or_start_fresh(str(tmp_path / "folder"), None, "nac", Log())


def _trained(learner, steps: int = 40):
    rng = np.random.default_rng(0)
    for _ in range(steps):
        learner.observe(rng.normal(size=2), int(rng.integers(2)), float(rng.normal()), rng.normal(size=2))
    return learner


LEARNERS = {
    "nac robust": lambda: build_acil("nac", 2, 2, {}),
    "ac paper": lambda: build_acil("ac", 2, 2, {"variant": "paper", "critic_batch": 5, "actor_batch": 5,
                                                 "critic_iterations": 2}),
    "spge": lambda: SPGE(SPGEConfig.fast(runs=2, rollouts=2, rollout_length=5), 2),
    "exp3": lambda: Exp3(2),
    "fixed": lambda: FixedMixture([0.3, 0.7], 2),
    "blocks with context": lambda: Blocks(BlocksConfig(turn=6, settle=1, context=[1]), 2),
}
# the field each learner restored last before (a bad one left the others already replaced)
LAST_FIELDS = {"nac robust": ("addons", {"kesten": {"gain": ["x", 1.0], "last_step": [0.0, 0.0]}}),
               "ac paper": ("rows", [[[0.0, 0.0], 0, 1.0, [0.0], None, False]]),
               "spge": ("rng", {"state": 5}), "exp3": ("high", "x"), "fixed": ("steps", 1.5),
               "blocks with context": ("rng", {"state": 5})}


@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_a_failed_load_leaves_the_learner_as_it_was(name: str) -> None:
    learner, donor = _trained(LEARNERS[name]()), _trained(LEARNERS[name](), 75)
    before = json.dumps(learner.state_dict())
    good = json.loads(json.dumps(donor.state_dict()))
    assert good != json.loads(before), "the donor's state differs, so a partial load would show"
    field, value = LAST_FIELDS[name]
    with pytest.raises(ValueError):
        learner.load_state_dict({**good, field: value})
    assert json.dumps(learner.state_dict()) == before
    learner.load_state_dict(good)  # the same state without the bad field loads
    assert json.dumps(learner.state_dict()) == json.dumps(good)


def test_a_failed_restore_leaves_the_mixer_core_as_it_was(tmp_path: Path) -> None:
    core = MixerCore(CONTROLLERS, _trained(build_acil("nac", 2, 2, {})), seed=5, command_timeout=1.0)
    before = json.dumps(core.checkpoint("nac"))
    payload = valid_checkpoint(tmp_path / "mixer.json")
    payload.pop("format")
    for bad in ({**payload, "tick": float("inf")}, {**payload, "learner": {**payload["learner"], "rows": "x"}}):
        with pytest.raises(ValueError):
            core.restore(bad, "nac")
        assert json.dumps(core.checkpoint("nac")) == before
    core.restore(payload, "nac")
    assert core.tick == payload["tick"] and core.learner.theta.tolist() == payload["learner"]["theta"]


def test_load_checkpoint_strips_the_format_marker_and_reads_older_files(tmp_path: Path) -> None:
    path = tmp_path / "mixer.json"
    payload = valid_checkpoint(path)
    assert payload["format"] == "improper_ros/checkpoint/1" and "format" not in load_checkpoint(path)
    payload.pop("format")
    path.write_text(json.dumps(payload))  # as written before the marker existed
    assert load_checkpoint(path) == payload


def test_sample_refuses_probabilities_that_are_not_finite() -> None:
    assert sample(np.array([0.5, 0.5]), 0.7) == 1
    for probs in ([np.nan, np.nan], [0.5, np.nan], [np.inf, 0.0], [-0.5, 1.5]):
        with pytest.raises(ValueError, match="cannot sample"):
            sample(np.array(probs), 0.3)


def test_a_file_refused_when_the_first_state_builds_the_learner_goes_aside(tmp_path: Path) -> None:
    """Rows of 3 state values agree with each other (start-up passes), not with the 2 of the
    states that arrive: the learner's own check refuses them, and the file goes aside as invalid."""
    path = tmp_path / "mixer.json"
    payload = valid_checkpoint(path)
    for row in payload["learner"]["rows"]:
        row[0], row[3] = [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]
    path.write_text(json.dumps(payload))
    log = Log()
    restored = read_checkpoint_or_start_fresh(str(path), CONTROLLERS, "nac", log)
    assert restored is not None and log.warnings == []
    core = MixerCore(CONTROLLERS, build_acil("nac", 2, 2, {"critic_batch": 50, "actor_batch": 50}), command_timeout=1.0)
    fresh = json.dumps(core.learner.state_dict())
    with pytest.raises(ValueError) as refused:
        core.restore(restored, "nac")
    restore_failed(str(path), refused.value, log)
    assert "is invalid: learner.rows[0].s must be a list of 2 finite numbers" in log.warnings[0]
    assert (tmp_path / "mixer.json.invalid-0").exists() and not path.exists()
    assert json.dumps(core.learner.state_dict()) == fresh, "the fresh learner is untouched"
