"""Start a node module as its own process with bad start-up values, and say what is wrong with how
it stopped: the rule is exit code 2 and exactly one `[FATAL] ...` line naming what it must name,
with no traceback (nodes/startup_errors.py)."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor

from improper_ros.experiments.demos.ros_processes import ros_environment

# a case: (node module under improper_ros.nodes, its ROS arguments, fragments the one line must contain)
Case = tuple[str, list[str], list[str]]


def run_node_module(module: str, args: list[str], domain: int) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", f"improper_ros.nodes.{module}", "--ros-args", *args],
                          env=ros_environment(domain), capture_output=True, text=True, timeout=60)


def fatal_line_problems(result: subprocess.CompletedProcess, fragments: Sequence[str]) -> list[str]:
    """What breaks the rule in `result`; empty when it kept it."""
    output = (result.stdout + result.stderr).strip()
    lines = output.splitlines()
    problems = [f"exit code {result.returncode}"] if result.returncode != 2 else []
    if "Traceback" in output:
        problems.append("a traceback")
    if len(lines) != 1 or not lines[0].startswith("[FATAL] "):
        problems.append(f"{len(lines)} lines, not one [FATAL] line")
    missing = [f for f in fragments if f not in output]
    if missing:
        problems.append(f"does not name {missing}")
    return problems


def bad_startup_failures(cases: Sequence[Case], domain: int) -> list[str]:
    """Run every case (three processes at a time keeps the 2-core machine usable); one line per broken rule."""
    with ThreadPoolExecutor(max_workers=3) as pool:
        results = list(pool.map(lambda case: run_node_module(case[0], case[1], domain), cases))
    failures = []
    for (module, args, fragments), result in zip(cases, results, strict=True):
        problems = fatal_line_problems(result, fragments)
        if problems:
            output = (result.stdout + result.stderr).strip()
            failures.append(f"{module} {' '.join(args)}: {', '.join(problems)}\n    {output[-600:]}")
    return failures
