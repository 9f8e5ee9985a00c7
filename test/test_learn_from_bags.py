"""`improper-ros learn` / learn_from_bags: a mixture learned off-policy from bags, and every refusal.

The bags are written here (rosbags writer) from a small system with memory: a level s that each tick
moves 10 % of the way to 1 when controller 0 is drawn and to 0 otherwise, and the reward
-(s - 0.7)^2. The best fixed mixture gives controller 0 about 0.71 (the mean level is p, its variance
adds a little); the logs were drawn from 0.6, so reaching 0.7 needs the importance weights.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from improper_ros import LearnRefused, learn_from_bags
from improper_ros.bag.writer import BagWriter
from improper_ros.core.baselines import FixedMixture
from improper_ros.core.checkpoint import load_checkpoint
from improper_ros.core.checkpoint_schema import check_mixer_checkpoint
from improper_ros.core.mixer_core import MixerCore

REPO = Path(__file__).resolve().parents[1]
CONTROLLERS = "slow,fast"
TARGET, RATE = 0.7, 0.1
PROGRESS = re.compile(r"\d+%\|")  # a tqdm bar's line


def simulate(p0: float, ticks: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Selections and rewards of `ticks` ticks under the fixed mixture (p0, 1 - p0)."""
    rng = np.random.default_rng(seed)
    selected = (rng.random(ticks) >= p0).astype(int)
    level, rewards = 0.5, np.empty(ticks)
    for t, m in enumerate(selected):
        level += RATE * ((1.0 if m == 0 else 0.0) - level)
        rewards[t] = -((level - TARGET) ** 2)
    return selected, rewards


def true_value(p0: float) -> float:
    return float(simulate(p0, 200_000, seed=99)[1][1000:].mean())


def write_run(path: Path, p0: float, ticks: int, seed: int, probabilities: bool = True,
              controllers: str = CONTROLLERS) -> Path:
    """One run as the mixer records it: per tick mixer/probabilities, mixer/selected, reward, state."""
    selected, rewards = simulate(p0, ticks, seed)
    with BagWriter(path) as bag:
        types = bag.typestore.types
        topics = [("/mixer/selected", "std_msgs/msg/Int32"), ("/reward", "std_msgs/msg/Float64"),
                  ("/state", "std_msgs/msg/Float64MultiArray")]
        if probabilities:
            topics.append(("/mixer/probabilities", "std_msgs/msg/Float64MultiArray"))
        for topic, msgtype in topics:
            bag.add_topic(topic, msgtype)
        dimension = types["std_msgs/msg/MultiArrayDimension"](label=controllers, size=2, stride=2)
        labelled = types["std_msgs/msg/MultiArrayLayout"](dim=[dimension], data_offset=0)
        plain = types["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
        array = types["std_msgs/msg/Float64MultiArray"]
        for t in range(ticks):
            stamp = t * 10_000_000
            bag.write_message("/state", stamp, array(layout=plain, data=np.array([float(t % 7)])))
            if probabilities:
                bag.write_message("/mixer/probabilities", stamp + 1, array(layout=labelled,
                                                                            data=np.array([p0, 1.0 - p0])))
            bag.write_message("/mixer/selected", stamp + 1, types["std_msgs/msg/Int32"](data=int(selected[t])))
            bag.write_message("/reward", stamp + 2, types["std_msgs/msg/Float64"](data=float(rewards[t])))
    return path


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    root = tmp_path_factory.mktemp("runs")
    return [write_run(root / f"run{seed}", 0.6, 4000, seed) for seed in range(3)]


def test_learned_mixture_is_near_the_best_fixed_one_and_loads_as_the_mixers_checkpoint(
        bags: list[Path], tmp_path: Path) -> None:
    """Measured: learned 0.70 from logs at 0.6 (ESS 126 of 399 windows), true value -0.0111 = the grid's best
    (0.70); the logging mixture's -0.0231. The estimate -0.0119 [-0.0139, -0.0102] holds the true value."""
    learned = learn_from_bags(bags, tmp_path / "learned.json", report=tmp_path / "report", horizon=30,
                              grid_step=0.05, progress=False)

    grid = np.round(np.arange(0.0, 1.0001, 0.05), 2)
    values = [true_value(p) for p in grid]
    best = float(grid[int(np.argmax(values))])
    assert abs(best - 0.7) <= 0.051  # the system is what the docstring says
    assert learned.controllers == ["slow", "fast"]
    assert abs(learned.probabilities[0] - best) <= 0.051
    learned_value, logged_value = true_value(learned.probabilities[0]), true_value(0.6)
    assert learned_value - max(values) >= 0.1 * (logged_value - max(values))  # closes >= 90 % of the gap
    chosen = learned.result["chosen"]
    assert chosen["interval"][0] <= learned_value <= chosen["interval"][1]
    assert chosen["ess"] >= learned.result["min_ess"]

    payload = load_checkpoint(tmp_path / "learned.json")
    check_mixer_checkpoint(payload, ["slow", "fast"], "fixed")
    core = MixerCore(["slow", "fast"], FixedMixture([0.5, 0.5], 2), seed=1)
    core.restore(payload, "fixed")
    np.testing.assert_allclose(core.mixture(None), learned.probabilities)
    report = json.loads((tmp_path / "report" / "report.json").read_text())
    assert report["chosen"]["candidate"] == learned.probabilities
    assert (tmp_path / "report" / "candidates.png").read_bytes()[:4] == b"\x89PNG"
    assert "Chosen" in (tmp_path / "report" / "report.md").read_text()


def _learn(*args: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "improper_ros.cli", "learn", *args]
    return subprocess.run(command, capture_output=True, text=True, cwd=REPO, timeout=300)


def _refused(result: subprocess.CompletedProcess, out: Path, says: str) -> None:
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    lines = [line for line in map(str.strip, re.split("[\r\n]", result.stderr)) if line and not PROGRESS.search(line)]
    assert len(lines) == 1 and lines[0].startswith("error: ") and says in lines[0], result.stderr
    assert not out.exists() and not (out.parent / "report").exists()


def test_the_command_writes_checkpoint_and_report(bags: list[Path], tmp_path: Path) -> None:
    out = tmp_path / "learned.json"
    result = _learn(*map(str, bags), "--out", str(out), "--report", str(tmp_path / "report"), "--horizon", "30",
                    "--grid-step", "0.05", "--bootstrap", "200")
    assert result.returncode == 0, result.stderr
    assert "learned mixture 0.700 0.300 (slow, fast)" in result.stdout
    printed = _learn(*map(str, bags), "--out", str(tmp_path / "again.json"), "--horizon", "30", "--grid-step", "0.05",
                     "--bootstrap", "200", "--json")
    unvouched = json.loads(printed.stdout, parse_constant=pytest.fail)["candidates"][0]  # strict JSON: no NaN
    assert unvouched["candidate"] == [0.0, 1.0] and unvouched["value"] is None and not unvouched["vouched"]
    assert load_checkpoint(out)["learner"]["probabilities"] == [0.7, 0.3]
    assert sorted(p.name for p in (tmp_path / "report").iterdir()) == ["candidates.png", "report.json", "report.md"]


def test_a_bag_without_probabilities_is_refused_and_learns_with_its_logging_mixture(tmp_path: Path) -> None:
    bag = write_run(tmp_path / "bag", 0.6, 2000, 0, probabilities=False)
    out = tmp_path / "learned.json"
    common = [str(bag), "--out", str(out), "--report", str(tmp_path / "report"), "--horizon", "30", "--grid-step",
              "0.05", "--bootstrap", "100"]
    _refused(_learn(*common), out, "has no mixer/probabilities")

    result = _learn(*common, "--logging-mixture", "0.6", "0.4")
    assert result.returncode == 0, result.stderr
    assert load_checkpoint(out)["controllers"] == ["controller0", "controller1"]


def test_a_controller_never_tried_is_refused(tmp_path: Path) -> None:
    bag = write_run(tmp_path / "bag", 1.0, 500, 0)
    out = tmp_path / "learned.json"
    _refused(_learn(str(bag), "--out", str(out), "--report", str(tmp_path / "report")), out,
             "controller fast was never tried in 500 ticks")


def test_too_small_an_effective_sample_size_is_refused_naming_the_threshold(tmp_path: Path) -> None:
    """300 ticks hold 101 windows of the default horizon (200), one of them disjoint: ESS <= 1 < 30."""
    bag = write_run(tmp_path / "bag", 0.6, 300, 0)
    out = tmp_path / "learned.json"
    _refused(_learn(str(bag), "--out", str(out), "--report", str(tmp_path / "report")), out,
             "effective sample size below 30 for every candidate")
    learned = learn_from_bags([bag], None, horizon=5, grid_step=0.05, progress=False)  # short windows: vouched
    assert learned.result["chosen"]["ess"] >= 30


def test_a_truncated_bag_is_refused(tmp_path: Path) -> None:
    bag = write_run(tmp_path / "bag", 0.6, 3000, 0)
    (file,) = bag.glob("*.mcap")
    file.write_bytes(file.read_bytes()[:-5000])
    out = tmp_path / "learned.json"
    _refused(_learn(str(bag), "--out", str(out), "--report", str(tmp_path / "report"), "--horizon", "30"), out,
             "cannot be read (corrupt MCAP")


def test_a_file_the_package_did_not_write_is_not_overwritten(bags: list[Path], tmp_path: Path) -> None:
    out = tmp_path / "notes.json"
    out.write_text('{"mine": true}')
    result = _learn(str(bags[0]), "--out", str(out), "--horizon", "30")
    assert result.returncode == 2 and "Traceback" not in result.stderr and "not overwritten" in result.stderr
    assert out.read_text() == '{"mine": true}'


def test_api_refusals_are_value_errors_with_one_line(bags: list[Path]) -> None:
    with pytest.raises(LearnRefused, match="not a probability vector"):
        learn_from_bags(bags, None, logging_mixture=[0.7, 0.7], progress=False)
    with pytest.raises(LearnRefused, match="no bags given"):
        learn_from_bags([], None, progress=False)
