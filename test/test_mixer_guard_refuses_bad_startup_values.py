"""The guarded switch's start-up values: each bad one stops the mixer with one [FATAL] line naming the
parameter, exit 2, no traceback; a candidate file that is not a checkpoint the mixer could load is
never touched (not moved aside, not rewritten)."""

from __future__ import annotations

from pathlib import Path

import pytest
from requirements import require

require("rclpy")

from fatal_line import bad_startup_failures  # noqa: E402

from improper_ros.core.baselines import FixedMixture  # noqa: E402
from improper_ros.core.checkpoint import save_checkpoint  # noqa: E402
from improper_ros.core.mixer_core import MixerCore  # noqa: E402

pytestmark = pytest.mark.ros

GUARDED = ["-p", "controllers:=[a, b]", "-p", "algorithm:=fixed", "-p", "switch_guard:=ope_lower_bound",
           "-p", "reward_limits:=[-100.0, 0.0]"]


def _fixed_checkpoint(path: Path, controllers: list[str]) -> None:
    core = MixerCore(controllers, FixedMixture([1.0 / len(controllers)] * len(controllers), len(controllers)))
    save_checkpoint(path, core.checkpoint("fixed"))


def test_every_bad_guard_value_is_one_fatal_line_and_exit_2(ros_domain_id: int, tmp_path: Path) -> None:
    users_file = tmp_path / "notes.json"
    users_file.write_text('{"mine": true}')
    other = tmp_path / "other.json"
    _fixed_checkpoint(other, ["x", "y", "z"])
    nac = tmp_path / "nac.json"
    core = MixerCore(["a", "b"], FixedMixture([0.5, 0.5], 2))
    save_checkpoint(nac, {**core.checkpoint("fixed"), "algorithm": "nac"})
    cases = [
        (["-p", "switch_guard:=bogus"], ["switch_guard", "'bogus'", "none, ope_lower_bound"]),
        (["-p", "controllers:=[a, b]", "-p", "switch_guard:=ope_lower_bound"],
         ["reward_limits", "needs the reward's range", "[low, high]"]),
        ([*GUARDED, "-p", "hold_ticks:=5"], ["hold_ticks", "= 5", "one decision per tick"]),
        ([*GUARDED, "-p", "guard_bound:=bogus"], ["guard_bound", "'bogus'", "empirical_bernstein, student_t"]),
        ([*GUARDED, "-p", "guard_segment:=100", "-p", "guard_window:=150"],
         ["guard_window", "= 150", "at least 2 x guard_segment = 200"]),
        ([*GUARDED, "-p", "guard_trusted:=[0.9, 0.9]"], ["guard_trusted", "[0.9, 0.9]", "sum to 1.8"]),
        ([*GUARDED, "-p", "guard_confidence:=1.5"], ["guard_confidence", "1.5"]),
        ([*GUARDED, "-p", f"guard_candidate:={tmp_path / 'absent.json'}"], ["guard_candidate", "no such file"]),
        ([*GUARDED, "-p", f"guard_candidate:={users_file}"],
         ["guard_candidate", "is not a checkpoint the mixer wrote"]),
        ([*GUARDED, "-p", f"guard_candidate:={tmp_path}"], ["guard_candidate", "is a directory"]),
        ([*GUARDED, "-p", f"guard_candidate:={other}"], ["guard_candidate", "is for controllers ['x', 'y', 'z']"]),
        ([*GUARDED, "-p", f"guard_candidate:={nac}"], ["guard_candidate", "is for algorithm 'nac'"]),
    ]
    before = {path: path.read_bytes() for path in (users_file, other, nac)}
    failures = bad_startup_failures([("mixer_node", args, fragments) for args, fragments in cases], ros_domain_id)
    assert not failures, "\n".join(failures)
    assert {path: path.read_bytes() for path in before} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["nac.json", "notes.json", "other.json"]
