"""`improper-ros evaluate BAG --candidate-checkpoint CKPT`: the off-policy value of the policy a mixer checkpoint
holds, pi_Theta(. | s_t) at every logged state, beside the fixed candidates; a checkpoint that does not fit
the log is refused, saying why.

The log is synthetic and its truth exact: states drawn uniformly from three queue states, the logging policy
a contextual softmax(Theta_log f(s)), a slot serving a non-empty queue costs 1 and one serving an empty queue
3. The value of any policy over a segment of L ticks is then sum_k gamma^k E_s[sum_m pi(m | s) r(s, m)].
Measured (seed 0, 4,000 ticks, 400 segments of 10, gamma 0.9): the candidate's PDIS is 0.067 from its true
value (-7.169 against -7.236; bound 0.14), the logging policy's 0.13 (-10.078 against -10.209; bound 0.26);
the candidate's 95% interval is (-7.99, -6.37); the fixed (0.5, 0.5) mixture's PDIS -10.53.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_evaluate_report_numbers import write_mixer_bag

from improper_ros.core.acil_variants import build_acil
from improper_ros.core.checkpoint import save_checkpoint
from improper_ros.core.contextual_policy import ContextualPolicy
from improper_ros.evaluate.off_policy import estimate_bag

REPO = Path(__file__).resolve().parents[1]
TICKS, SEGMENT, GAMMA = 4_000, 10, 0.9
STATES = np.array([[0.0, 3.0], [3.0, 0.0], [1.0, 1.0]])
POLICY = {"policy_features": "bias_state", "policy_feature_scale": 5.0}
THETA_LOG = [0.0, 0.5, -0.5, 0.0, 0.0, 0.0]  # leans the right way a little: pi(serve0 | 3, 0) = 0.65
THETA_CANDIDATE = [0.0, 2.0, -2.0, 0.0, -2.0, 2.0]  # LQF-like: pi(serve0 | 3, 0) = 0.98


def _cost(state: np.ndarray, controller: int) -> float:
    return 1.0 if state[controller] > 0 else 3.0


def _probabilities(theta: list[float], states: np.ndarray) -> np.ndarray:
    policy = ContextualPolicy(POLICY["policy_features"], POLICY["policy_feature_scale"], 2, 2)
    return np.array([policy.probabilities(np.asarray(theta), s) for s in states])


def _true_value(theta: list[float]) -> float:
    pi = _probabilities(theta, STATES)
    costs = np.array([[_cost(s, m) for m in range(2)] for s in STATES])
    return float(-np.mean(np.sum(pi * costs, axis=1)) * np.sum(GAMMA ** np.arange(SEGMENT)))


def _log(path: Path, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    states = STATES[rng.integers(0, 3, TICKS)]
    probabilities = _probabilities(THETA_LOG, states)
    selected = (rng.random(TICKS) >= probabilities[:, 0]).astype(int)
    rewards = [-_cost(s, m) for s, m in zip(states, selected, strict=True)]
    write_mixer_bag(path, probabilities=probabilities.tolist(), selected=selected.tolist(), rewards=rewards,
                    states=states.tolist(), state_names=["q0", "q1"])


def _checkpoint(path: Path, theta: list[float], controllers=("serve0", "serve1"), settings=POLICY) -> Path:
    learner = build_acil("nac", 2, 2, {**settings, "theta_init": theta})
    save_checkpoint(path, {"controllers": list(controllers), "algorithm": "nac", "learner": learner.state_dict()})
    return path


def test_a_contextual_checkpoint_is_valued_at_the_logged_states(tmp_path: Path) -> None:
    _log(tmp_path / "bag")
    logging = _checkpoint(tmp_path / "logging.json", THETA_LOG)
    candidate = _checkpoint(tmp_path / "candidate.json", THETA_CANDIDATE)
    result = estimate_bag(tmp_path / "bag", [[0.5, 0.5]], progress=False, checkpoints=[logging, candidate],
                          segment_length=SEGMENT, gamma=GAMMA)
    fixed, same, other = result["estimates"]
    assert [e["label"] for e in result["estimates"]] == ["0.5 0.5", f"checkpoint {logging}", f"checkpoint {candidate}"]
    # the logging policy itself: every ratio is 1, the estimate is the mean discounted segment return
    assert same["mean_weight"] == pytest.approx(1.0, abs=1e-12) and same["ess"] == pytest.approx(TICKS / SEGMENT)
    assert abs(same["pdis"] - _true_value(THETA_LOG)) < 0.26
    truth = _true_value(THETA_CANDIDATE)
    assert truth > _true_value(THETA_LOG) + 1.0  # the candidate is much better: the test can tell them apart
    assert abs(other["pdis"] - truth) < 0.14, (other["pdis"], truth)
    assert other["pdis_interval"][0] < truth < other["pdis_interval"][1]
    assert other["pdis"] > fixed["pdis"] + 1.0


def test_the_cli_prints_the_checkpoint_beside_the_fixed_mixture(tmp_path: Path) -> None:
    _log(tmp_path / "bag")
    candidate = _checkpoint(tmp_path / "candidate.json", THETA_CANDIDATE)
    command = [sys.executable, "-m", "improper_ros.cli", "evaluate", str(tmp_path / "bag"), "--candidate", "0.5",
               "0.5", "--candidate-checkpoint", str(candidate), "--segment", str(SEGMENT)]
    done = subprocess.run(command, capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stderr
    rows = [line for line in done.stdout.splitlines() if line.strip()][2:]
    assert rows[0].startswith("0.5 0.5") and rows[1].startswith(f"checkpoint {candidate}")


def test_checkpoints_that_do_not_fit_the_log_are_refused(tmp_path: Path) -> None:
    _log(tmp_path / "bag")
    cases = {
        "others.json": (_checkpoint(tmp_path / "others.json", THETA_LOG, ("a", "b")), "is for controllers"),
        "spge.json": (tmp_path / "spge.json", "holds a 'spge' learner"),
        "short.json": (tmp_path / "short.json", "theta has 4 weights, not 2 x 3"),
        "torn.json": (tmp_path / "torn.json", "not a checkpoint the mixer wrote"),
        "missing.json": (tmp_path / "missing.json", "does not exist"),
    }
    save_checkpoint(tmp_path / "spge.json", {"controllers": ["serve0", "serve1"], "learner": {
        "fingerprint": {"learner": "spge"}, "theta": [0.0, 0.0]}})
    short = build_acil("nac", 2, 2, POLICY).state_dict()
    save_checkpoint(tmp_path / "short.json", {"controllers": ["serve0", "serve1"],
                                              "learner": {**short, "theta": short["theta"][:4]}})
    (tmp_path / "torn.json").write_text('{"controllers": ["serve0"')
    for path, message in cases.values():
        with pytest.raises(ValueError, match=message):
            estimate_bag(tmp_path / "bag", [], progress=False, checkpoints=[path], segment_length=SEGMENT)
    assert (tmp_path / "torn.json").read_text() == '{"controllers": ["serve0"'  # read, never moved or rewritten
