"""The real mixer node on malformed checkpoints: no crash, no restart loop, the user's files untouched.

Every case of checkpoint_cases (35 files of ours that are wrong some way, 6 paths the mixer did not
write, and a valid checkpoint as the positive control) starts a mixer node process with
checkpoint_path on it, 4 at a time, stopped by SIGINT once it is up (its "active" line) or after
it has exited by itself:

- a file of ours: the node starts (exit 0 on SIGINT), logs one WARN naming the file and the reason,
  and the file is moved aside byte for byte; the path is then free;
- a path the mixer did not write (a folder, a user's file, a fifo): exit 2 with one [FATAL] line
  naming checkpoint_path, and the path is as it was (fingerprint before = after), nothing renamed
  (before this check, a folder `d` became `d.corrupt-0`);
- the valid checkpoint: no WARN, the file untouched;
- no log holds a traceback.

All cases run as children forked from one process that imported the package (mixer_zygote: the
node's own main(), rclpy.init and all, in a fresh process), and a representative four as
`python -m improper_ros.nodes.mixer_node` processes, as `ros2 run` starts them. Measured on the
shared 2-core machine: 42 `python -m` starts took 107 s wall at load 11 (34 s of CPU); the 42 forked
ones 38 s at load 12 (15 s of CPU) and 10.6 to 19.5 s at load 7, and 3 forked starts in a row 3.6 s.
test_restarting_on_a_bad_checkpoint_twice_meets_it_once restarts the node on the same path, and
test_a_checkpoint_that_fits_only_at_the_first_state_is_set_aside_there runs a graph over DDS.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from checkpoint_cases import FOREIGN_CASES, MISMATCH_CASES, OURS_CASES, fingerprint, valid_checkpoint
from mixer_dds_harness import Harness, controller, domain_for, mixer

from improper_ros.core.acil_variants import build_acil
from improper_ros.core.checkpoint import save_checkpoint
from improper_ros.core.mixer_core import MixerCore
from improper_ros.experiments.demos.ros_processes import NodeProcess, parameter_args, ros_environment

pytestmark = pytest.mark.ros

PARALLEL = 4
READY = "active: forwarding"
ROOT = Path(__file__).resolve().parents[1]
# through `python -m` as well: one of each kind of outcome
REPRESENTATIVE = ("valid", "NaN theta", "algorithm of another mixer", "a directory")


@dataclass
class Run:
    returncode: int
    log: str


def _mixer_args(checkpoint: Path) -> list[str]:
    return parameter_args({"controllers": "[a,b]", "algorithm": "nac", "checkpoint_path": str(checkpoint),
                           "command_type": "std_msgs/msg/Int32", "state_type": "sensor_msgs/msg/JointState"})


def run_mixer(checkpoint: Path, domain: int, log: Path) -> Run:
    """Start a learning mixer (`python -m`) on `checkpoint`; SIGINT it once it is up; its exit code and log."""
    process = NodeProcess("mixer_node", _mixer_args(checkpoint), domain, log, "mixer")
    deadline = time.monotonic() + 60.0
    while process.alive() and READY not in log.read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    return Run(process.stop(), log.read_text())


def run_forked(runs: dict[str, tuple[Path, Path]], domain: int, folder: Path,
               parallel: int = PARALLEL) -> dict[str, Run]:
    """name -> (checkpoint, log): the same runs as run_mixer, each a child of mixer_zygote (one import for all)."""
    spec = folder / "runs.json"
    spec.write_text(json.dumps({
        "runs": [{"name": name, "args": _mixer_args(path), "log": str(log)} for name, (path, log) in runs.items()],
        "ready": READY, "timeout": 60.0, "parallel": parallel,
    }))
    env = ros_environment(domain)
    env["PYTHONPATH"] = str(ROOT)  # the package as `python -m` from the repository sees it
    done = subprocess.run([sys.executable, str(ROOT / "test" / "mixer_zygote.py"), str(spec)], env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    codes = json.loads(done.stdout)
    return {name: Run(codes[name], log.read_text()) for name, (_, log) in runs.items()}


def _case_paths(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """case -> (the path given as checkpoint_path, its fingerprint), each in a folder of its own."""
    cases = {"valid": valid_checkpoint, **OURS_CASES, **FOREIGN_CASES}
    paths = {}
    for i, (name, write) in enumerate(cases.items()):
        folder = tmp_path / f"case{i}"
        folder.mkdir()
        path = folder / "mixer.json"
        write(path)
        paths[name] = (path, fingerprint(path))
    return paths


def _problems(name: str, path: Path, before: str, run: Run) -> list[str]:
    """What is wrong with one case's run (empty: as expected)."""
    problems = []
    if "Traceback" in run.log:
        problems.append("a traceback")
    others = sorted(p.name for p in path.parent.iterdir() if p.name not in ("mixer.json", "mixer.log"))
    warnings = [line for line in run.log.splitlines() if "[WARN]" in line and "checkpoint" in line]
    if name == "valid":
        if run.returncode != 0 or warnings or others or fingerprint(path) != before:
            problems.append(f"valid checkpoint not kept as it was (rc {run.returncode}, {warnings}, {others})")
    elif name in FOREIGN_CASES:
        fatal = [line for line in run.log.splitlines() if line.strip()]
        if run.returncode != 2 or len(fatal) != 1 or not fatal[0].startswith("[FATAL]") \
                or "checkpoint_path" not in fatal[0]:
            problems.append(f"not refused in one line: rc {run.returncode}, {fatal[:3]}")
        if fingerprint(path) != before or others:
            problems.append(f"the user's path changed: {others}")
    else:
        aside = f"mixer.json.{'mismatch' if name in MISMATCH_CASES else 'invalid'}-0"
        if run.returncode != 0:
            problems.append(f"exit code {run.returncode}")
        if len(warnings) != 1 or str(path) not in warnings[0] or aside not in warnings[0]:
            problems.append(f"not one WARN naming the file and where it went: {warnings}")
        if path.exists() or others != [aside] or fingerprint(path.parent / aside) != before:
            problems.append(f"not moved aside byte for byte: {others}")
    return problems


def _check(cases: dict[str, tuple[Path, str]], runs: dict[str, Run]) -> None:
    failed = {name: problems for name, (path, before) in cases.items()
              if (problems := _problems(name, path, before, runs[name]))}
    assert not failed, failed


def test_every_malformed_checkpoint_through_forked_node_processes(tmp_path: Path, ros_domain_id: int) -> None:
    cases = _case_paths(tmp_path)
    assert len(cases) - 1 >= 30
    runs = {name: (path, path.parent / "mixer.log") for name, (path, _) in cases.items()}
    _check(cases, run_forked(runs, ros_domain_id, tmp_path))


def test_representative_checkpoints_through_python_m_processes(tmp_path: Path, ros_domain_id: int) -> None:
    cases = {name: value for name, value in _case_paths(tmp_path).items() if name in REPRESENTATIVE}

    def run(name: str) -> tuple[str, Run]:
        path = cases[name][0]
        return name, run_mixer(path, ros_domain_id, path.parent / "mixer.log")

    with ThreadPoolExecutor(PARALLEL) as pool:
        _check(cases, dict(pool.map(run, cases)))


def test_restarting_on_a_bad_checkpoint_twice_meets_it_once(tmp_path: Path, ros_domain_id: int) -> None:
    path = tmp_path / "mixer.json"
    OURS_CASES["tick Infinity"](path)
    before = fingerprint(path)
    # one after the other, forked (the first start through `python -m` is in the test above)
    runs = list(run_forked({f"start {i}": (path, tmp_path / f"mixer-{i}.log") for i in range(3)}, ros_domain_id,
                           tmp_path, parallel=1).values())
    assert [run.returncode for run in runs] == [0, 0, 0]
    assert "tick must be an integer" in runs[0].log, "the first start sees the bad file"
    assert all("[WARN]" not in run.log and "Traceback" not in run.log for run in runs[1:]), runs[1].log
    assert sorted(p.name for p in tmp_path.glob("mixer.json*")) == ["mixer.json.invalid-0"]
    assert fingerprint(tmp_path / "mixer.json.invalid-0") == before


def test_a_checkpoint_that_fits_only_at_the_first_state_is_set_aside_there(tmp_path: Path) -> None:
    """Valid at start-up, but for 2 state values where the graph sends 4: the first state's restore
    fails inside the state callback (which once crashed the node, and every restart again); now the
    file goes aside with a WARN, and the node learns on from theta_0 over DDS."""
    learning = {"algorithm": "nac", "actor_batch": "10", "critic_batch": "5", "critic_iterations": "1"}
    learner = build_acil("nac", 2, 2, {"actor_batch": 10, "critic_batch": 5, "critic_iterations": 1})
    learner.observe(np.zeros(2), 0, 1.0, np.ones(2))
    checkpoint = tmp_path / "mixer.json"
    save_checkpoint(checkpoint, MixerCore(["c0", "c1"], learner, command_timeout=1.0).checkpoint("nac"))
    before = fingerprint(checkpoint)
    domain = domain_for(11)
    harness = Harness(domain)
    controllers = [controller(f"c{i}", i, domain, tmp_path) for i in range(2)]
    node = mixer(domain, tmp_path, {**learning, "controllers": "[c0,c1]", "checkpoint_path": str(checkpoint)})
    try:
        harness.wait_for(lambda: harness.learning and harness.learning[-1][1]["steps"] > 20, 30.0,
                         "the mixer learning after the first state")
        assert node.alive()
    finally:
        for process in (node, *controllers):
            process.stop()
        harness.close()
    log = (tmp_path / "mixer.log").read_text()
    assert "is valid; it is restored when the first state arrives" in log, "start-up accepted the file"
    assert "does not fit this mixer: checkpoint is for another learner" in log and "Traceback" not in log, log
    assert fingerprint(tmp_path / "mixer.json.mismatch-0") == before
    assert json.loads(checkpoint.read_text())["learner"]["steps"] > 20, "the fresh learning was saved on stop"
