"""The command-line options and the run shared by the suite's bench scripts (bench/generality.py,
bench/robot_mixture.py): seeds, scale, trial cache, JSON and where the trials run."""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from improper_ros.experiments.generality.learner_specs import LearnerSpec
from improper_ros.experiments.generality.suite import run_suite
from improper_ros.experiments.trials.arguments import add_engine_arguments
from improper_ros.experiments.trials.engine import Engine


def add_suite_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--scale", type=float, default=1.0, help="scale budgets and judge windows (< 1: a quick look)")
    parser.add_argument("--cache", type=Path, default=Path("build/.trials"))
    parser.add_argument("--json", type=Path, required=True)
    add_engine_arguments(parser)


def check_suite_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace,
                          learners: Sequence[LearnerSpec]) -> None:
    """parser.error (exit 2, one line) on what the suite cannot judge."""
    if args.seeds < 2:
        parser.error("--seeds: at least 2 (the best fixed mixture is picked on the other seeds)")
    if len({spec.label for spec in learners}) < len(learners):
        parser.error("two learners share a label: name one with LABEL=SPEC")


def run_suite_from_args(args: argparse.Namespace, tasks: Sequence[Any], learners: Sequence[LearnerSpec], desc: str,
                        **options: Any) -> tuple[dict[str, Any], str, float]:
    """(results by task, where the trials ran, wall seconds) of run_suite on the engine the options name."""
    began = time.perf_counter()
    with Engine(args.workers, args.scheduler, None if args.no_cache else args.cache, desc=desc) as engine:
        results = run_suite(tasks, learners, args.seeds, engine, scale=args.scale, **options)
        where = engine.where
    return results, where, time.perf_counter() - began
