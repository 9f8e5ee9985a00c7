"""Imports run one way, core <- envs/policies <- api/gym/evaluate/bag <- nodes <- experiments, with no cycles;
and everything below the nodes runs without ROS (importing it loads no rclpy)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

from import_layers import cycles, import_graph, layer_violations, module_names

import improper_ros

ROOT = Path(improper_ros.__file__).parent
ROS_FREE_LAYERS = ("core", "envs", "policies", "api", "gym", "evaluate", "bag")


def test_no_import_goes_up_the_layers_and_none_makes_a_cycle() -> None:
    graph = import_graph(ROOT)
    assert len(graph) > 100 and sum(map(len, graph.values())) > 300  # the whole package was read
    assert layer_violations(graph) == []
    assert cycles(graph) == []


def test_a_planted_import_of_experiments_from_the_api_is_found(tmp_path: Path) -> None:
    copy = tmp_path / "improper_ros"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns("__pycache__"))
    learn = copy / "api" / "learn.py"
    learn.write_text(learn.read_text() + "\n\ndef _planted() -> None:\n"
                     "    from improper_ros.experiments.paper.cases import CASES  # noqa: F401\n")
    assert layer_violations(import_graph(copy)) == [
        "improper_ros.api.learn -> improper_ros.experiments.paper.cases (api imports experiments, a higher layer)"]


def test_a_planted_cycle_inside_a_layer_is_found(tmp_path: Path) -> None:
    copy = tmp_path / "improper_ros"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns("__pycache__"))
    mixture = copy / "core" / "mixture.py"  # core.acil imports core.mixture; now mixture imports acil back
    mixture.write_text(mixture.read_text() + "\n\ndef _planted() -> None:\n"
                       "    from improper_ros.core.acil import ACIL  # noqa: F401\n")
    graph = import_graph(copy)
    assert layer_violations(graph) == []
    assert any({"improper_ros.core.acil", "improper_ros.core.mixture"} <= set(c) for c in cycles(graph))


def test_the_layers_below_the_nodes_load_no_ros_module() -> None:
    modules = [name for name in module_names(ROOT) if name.split(".")[1:2] and name.split(".")[1] in ROS_FREE_LAYERS]
    assert len(modules) > 60
    code = (
        "import importlib, sys\n"
        f"for name in {modules!r}: importlib.import_module(name)\n"
        "loaded = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'std_msgs', 'sensor_msgs'))\n"
        "print(','.join(loaded))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                            cwd=ROOT.parent)
    assert result.stdout.strip() == "", f"ROS modules loaded below the nodes: {result.stdout}"
