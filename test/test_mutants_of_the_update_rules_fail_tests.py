"""A mutation check of the core's update rules: each mutant of the learner fails at least one test.

The package's source is copied to a temporary folder, one rule is rewritten there, and the core
tests that should notice run against the copy in a subprocess (the copy comes first on sys.path).
The unmutated copy passes the same tests, so a failure is the mutant's. A mutant whose line is gone
fails here loudly: update it with the rule it targets.

Measured (loaded 2-core VM): 3-9 s per mutant (the output iterate's 3,000 seeds take longest), 6 s
for the unmutated copy, 38 s in all. Each mutant fails; the transcription as it was before it had
its own softmax passed with the softmax mutant (its four update-rule cases).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAPER = "test/test_acil_is_the_papers_algorithm.py"
BY_HAND = "test/test_acil_updates_match_hand_computation.py"
ADDONS = "test/test_acil_addons_by_hand.py"
WHOLE_CYCLE = f"{ADDONS}::test_whole_cycle_scores_the_critic_phase_too"
OUTPUT = f"{PAPER}::test_output_is_a_uniformly_drawn_iterate"
BOTH_FLAGS = "test/test_terminated_and_truncated_step_is_a_termination.py"
BLOCKS_BY_HAND = "test/test_blocks_updates_match_hand_computation.py"
BLOCKS = "improper_ros/core/blocks.py"
HALVING_BY_HAND = "test/test_halving_race_matches_hand_computation.py"
HALVING = "improper_ros/core/halving.py"


@dataclass(frozen=True)
class Mutant:
    source: str  # relative to the repository
    edits: tuple[tuple[str, str], ...]  # (original, mutated): each original occurs exactly once
    tests: tuple[str, ...]  # the tests that must notice (run with -x, in this order)


ACIL = "improper_ros/core/acil.py"
MUTANTS = {
    "softmax at temperature 1/2": Mutant(
        "improper_ros/core/mixture.py",
        (("z = np.exp(theta - np.max(theta))", "z = np.exp(2.0 * (theta - np.max(theta)))"),), (PAPER,)),
    "every reward dropped": Mutant(
        ACIL, (("td = np.asarray(rewards, dtype=float) + ", "td = 0.0 * np.asarray(rewards, dtype=float) + "),),
        (WHOLE_CYCLE,)),
    "whole_cycle drops the critic rows' rewards": Mutant(
        "improper_ros/core/acil_addons.py",
        (("self._critic_rows.extend(rows)",
          "self._critic_rows.extend((s, m, 0.0, s2, p, d) for s, m, _, s2, p, d in rows)"),), (WHOLE_CYCLE,)),
    "score's sign flipped (pi - e_m)": Mutant(
        ACIL, (("psi = -probs\n", "psi = probs.copy()\n"),
               ("] += 1.0  # psi(m) = e_m - pi", "] -= 1.0  # psi(m) = e_m - pi")), (PAPER, BY_HAND)),
    "Fisher's lambda taken as 1": Mutant(
        ACIL, (("fisher + self.config.fisher_regularization * np.eye", "fisher + 1.0 * np.eye"),), (PAPER, BY_HAND)),
    "critic step without 1/H": Mutant(
        ACIL, (("direction = td @ phi / len(td)", "direction = td @ phi"),), (PAPER, BY_HAND)),
    "a terminated-and-truncated step learned as a cut": Mutant(
        "improper_ros/core/rollout.py", (("if truncated and not terminated:", "if truncated:"),),
        (f"{BOTH_FLAGS}::test_acil_bootstraps_nothing_from_it",)),
    "blocks: the difference's sign flipped": Mutant(
        BLOCKS, (("d = (means[0] - means[1])", "d = (means[1] - means[0])"),), (BLOCKS_BY_HAND,)),
    "blocks: the step not normalised": Mutant(
        BLOCKS, (("eta * d / np.sqrt(s.mean_square)", "eta * d"),), (BLOCKS_BY_HAND,)),
    "blocks: the settling ticks scored": Mutant(
        BLOCKS, (("if s.turn_length >= c.settle:", "if True:"),), (BLOCKS_BY_HAND,)),
    "blocks: the answer is the last iterate": Mutant(
        BLOCKS, (("s.average = ((1.0 - c.average_weight) * np.asarray(s.average) + c.average_weight * theta).tolist()",
                  "s.average = theta.tolist()"),), (BLOCKS_BY_HAND,)),
    "halving: the worst kept": Mutant(
        HALVING, (("key=lambda a: (-scores[a], a)", "key=lambda a: (scores[a], a)"),), (HALVING_BY_HAND,)),
    "halving: the settling ticks scored": Mutant(
        HALVING, (("if s.block_length >= c.settle:", "if True:"),), (HALVING_BY_HAND,)),
    "halving: rounds do not double their blocks": Mutant(
        HALVING, (("repeats = self.config.blocks * 2 ** s.round", "repeats = self.config.blocks"),),
        (HALVING_BY_HAND,)),
    "halving: the baseline left out": Mutant(
        HALVING, (("totals = totals - np.asarray(s.feature_sums", "totals = totals + 0 * np.asarray(s.feature_sums"),),
        (HALVING_BY_HAND,)),
    "output iterate always the last": Mutant(
        ACIL, (("if self._output_rng.random() * self.actor_updates < 1.0:", "if True:"),), (OUTPUT,)),
}


def _copy(tmp_path: Path, mutant: Mutant | None) -> Path:
    root = tmp_path / "source"
    shutil.copytree(REPO / "improper_ros", root / "improper_ros", ignore=shutil.ignore_patterns("__pycache__"))
    if mutant is not None:
        path = root / mutant.source
        text = path.read_text()
        for original, mutated in mutant.edits:
            assert text.count(original) == 1, f"{mutant.source} no longer holds {original!r}: update the mutant"
            text = text.replace(original, mutated)
        path.write_text(text)
    return root


def _run_tests(root: Path, tests: tuple[str, ...]) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(root)}
    probe = subprocess.run([sys.executable, "-c", "import improper_ros; print(improper_ros.__file__)"],
                           capture_output=True, text=True, env=env, cwd=root, check=True)
    assert probe.stdout.strip() == str(root / "improper_ros" / "__init__.py"), "the copy is not the one imported"
    # cwd = the copy: `python -m` puts the cwd first on sys.path, so the repository's package cannot win
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                           "--rootdir", str(REPO), *(str(REPO / t) for t in tests)],
                          capture_output=True, text=True, env=env, cwd=root, check=False, timeout=300)


def test_the_unmutated_copy_passes_every_test_the_mutants_run(tmp_path: Path) -> None:
    tests = tuple(dict.fromkeys(t for m in MUTANTS.values() for t in m.tests))
    result = _run_tests(_copy(tmp_path, None), tests)
    assert result.returncode == 0, result.stdout[-3000:]


@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_the_mutant_fails_a_test(tmp_path: Path, name: str) -> None:
    mutant = MUTANTS[name]
    result = _run_tests(_copy(tmp_path, mutant), mutant.tests)
    assert result.returncode == 1, f"{name} survived:\n{result.stdout[-3000:]}"
    assert "1 failed" in result.stdout and " error" not in result.stdout, result.stdout[-3000:]  # failed, not broken
