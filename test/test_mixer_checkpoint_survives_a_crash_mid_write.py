"""A checkpoint interrupted mid-write never leaves a corrupt file: a crash between write and
rename keeps the previous checkpoint, a truncated temporary file is never read (and is swept
by the next save), and a damaged checkpoint is reported and moved aside, not overwritten.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from improper_ros.core import checkpoint as checkpoint_module
from improper_ros.core.acil import ACIL, ACILConfig
from improper_ros.core.acil_variants import build_acil
from improper_ros.core.checkpoint import (
    FORMAT_PREFIX,
    CheckpointError,
    NotOurCheckpoint,
    load_checkpoint,
    save_checkpoint,
    set_aside,
)
from improper_ros.core.mixer_core import MixerCore


def test_crash_between_write_and_rename_keeps_the_old_checkpoint(tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "mixer.json"
    save_checkpoint(path, {"theta": [1.0, 2.0]})

    def crash(*args, **kwargs):
        raise KeyboardInterrupt("killed between fsync and rename")

    monkeypatch.setattr(checkpoint_module.os, "replace", crash)
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(path, {"theta": [9.0, 9.0]})
    monkeypatch.undo()
    assert load_checkpoint(path) == {"theta": [1.0, 2.0]}
    assert list(tmp_path.glob(".mixer.json.tmp-*")), "the interrupted write stays a temporary file"


def test_truncated_temporary_file_is_ignored_and_swept(tmp_path: Path) -> None:
    path = tmp_path / "mixer.json"
    save_checkpoint(path, {"theta": [1.0, 2.0]})
    torn = tmp_path / ".mixer.json.tmp-99999"
    torn.write_text(json.dumps({"theta": [5.0, 6.0]})[:9])
    assert load_checkpoint(path) == {"theta": [1.0, 2.0]}
    save_checkpoint(path, {"theta": [3.0, 4.0]})
    assert not torn.exists()
    assert load_checkpoint(path) == {"theta": [3.0, 4.0]}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mixer.json"]


def test_unserialisable_payload_leaves_no_file(tmp_path: Path) -> None:
    path = tmp_path / "mixer.json"
    save_checkpoint(path, {"ok": 1})
    with pytest.raises(TypeError):
        save_checkpoint(path, {"bad": object()})
    assert load_checkpoint(path) == {"ok": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mixer.json"]


def test_damaged_checkpoint_is_reported_and_set_aside(tmp_path: Path) -> None:
    path = tmp_path / "mixer.json"
    path.write_bytes(FORMAT_PREFIX + b', "theta": [1.0, \xff')
    with pytest.raises(CheckpointError, match="not UTF-8"):
        load_checkpoint(path)
    aside = set_aside(path)
    assert not path.exists() and aside.read_bytes().startswith(FORMAT_PREFIX)
    assert load_checkpoint(path) is None


def test_a_damaged_file_without_the_format_marker_is_not_ours(tmp_path: Path) -> None:
    path = tmp_path / "mixer.json"
    path.write_bytes(b'{"theta": [1.0, \xff')
    with pytest.raises(NotOurCheckpoint, match="not a checkpoint the mixer wrote"):
        load_checkpoint(path)


def _learning_core(seed: int = 3) -> MixerCore:
    config = ACILConfig(actor_batch=4, critic_batch=2, critic_iterations=1)
    core = MixerCore(["a", "b"], ACIL(config, 2, 2), seed=seed, command_timeout=1e9)
    rng = np.random.default_rng(seed)
    for tick in range(40):
        core.on_command("a", 0, 0.0)
        core.on_command("b", 1, 0.0)
        core.on_state(rng.normal(size=2), 0.0, stamp=tick + 1)
        core.on_reward(float(rng.normal()))
    return core


def test_mixer_core_checkpoint_round_trip_restores_learner_rng_and_ticks(tmp_path: Path) -> None:
    core = _learning_core()
    assert core.learner.steps > 0 and np.any(core.learner.w)
    path = tmp_path / "mixer.json"
    save_checkpoint(path, core.checkpoint("nac"))
    fresh = MixerCore(["a", "b"], ACIL(ACILConfig(actor_batch=4, critic_batch=2, critic_iterations=1), 2, 2))
    fresh.restore(load_checkpoint(path), "nac")
    np.testing.assert_array_equal(fresh.learner.theta, core.learner.theta)
    np.testing.assert_array_equal(fresh.learner.w, core.learner.w)
    assert fresh.learner.phase == core.learner.phase and fresh.counters.ticks == core.counters.ticks
    assert fresh.rng.random() == core.rng.random(), "the sampling RNG continues where it stopped"


def test_checkpoint_of_other_controllers_is_refused_unchanged() -> None:
    payload = _learning_core().checkpoint("nac")
    other = MixerCore(["a", "c"], ACIL(ACILConfig(), 2, 2))
    theta = other.learner.theta.copy()
    with pytest.raises(ValueError, match="controllers"):
        other.restore(payload, "nac")
    np.testing.assert_array_equal(other.learner.theta, theta)


def test_checkpoint_of_another_algorithm_or_learner_is_refused_saying_why() -> None:
    payload = _learning_core().checkpoint("nac")
    other = MixerCore(["a", "b"], ACIL(ACILConfig(actor_batch=4, critic_batch=2, critic_iterations=1), 2, 2))
    theta = other.learner.theta.copy()
    with pytest.raises(ValueError, match="algorithm 'nac', this mixer runs 'ac'"):
        other.restore(payload, "ac")
    robust = MixerCore(["a", "b"], build_acil("nac", 2, 2, {}))
    with pytest.raises(ValueError, match="another learner: addons"):
        robust.restore(payload, "nac")  # same algorithm name, other add-ons and critic
    np.testing.assert_array_equal(other.learner.theta, theta)
