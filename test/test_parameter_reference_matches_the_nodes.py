"""The parameter reference (doc/reference/parameters.md) and the data `--help` prints
(improper_ros/nodes/declared_parameters.json) are what the nodes declare now.

Every executable's node is started for real (declared_parameters.collect, in a subprocess on this
test's ROS_DOMAIN_ID) and its parameters read back as `ros2 param describe` reads them. A parameter
added, removed or changed in a node (name, type, default, range, constraints, read-only, description)
fails here until `make params` rewrites both files.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from requirements import require

from improper_ros.nodes.parameter_text import DATA, EXECUTABLES, load, markdown

require("rclpy")  # the nodes (and their modules, which --help imports) need it
REPO = Path(__file__).resolve().parents[1]
PAGE = REPO / "doc" / "reference" / "parameters.md"

pytestmark = pytest.mark.ros


def _differences(stored: list[dict], live: list[dict]) -> list[str]:
    stored_by_name, live_by_name = ({e["name"]: e for e in entries} for entries in (stored, live))
    said = [f"{name}: not declared any more" for name in stored_by_name.keys() - live_by_name.keys()]
    said += [f"{name}: declared, not in the reference" for name in live_by_name.keys() - stored_by_name.keys()]
    said += [f"{name}: {stored_by_name[name]} is now {entry}" for name, entry in live_by_name.items()
             if name in stored_by_name and stored_by_name[name] != entry]
    if not said and [e["name"] for e in stored] != [e["name"] for e in live]:
        said.append("the declaration order changed")
    return said


def test_the_stored_declarations_are_what_every_node_declares(ros_domain_id: int, tmp_path: Path) -> None:
    written = tmp_path / "declared.json"
    done = subprocess.run(
        [sys.executable, "-m", "improper_ros.nodes.declared_parameters", "--write", "--json", str(written),
         "--markdown", str(tmp_path / "parameters.md")],
        cwd=REPO, env=dict(os.environ, AMENT_PREFIX_PATH=sys.prefix), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]
    live, stored = json.loads(written.read_text()), load(DATA)
    assert set(live["executables"]) == set(EXECUTABLES)
    problems = {exe: _differences(stored["executables"][exe]["parameters"], node["parameters"])
                for exe, node in live["executables"].items()}
    problems["every node (rclpy)"] = _differences(stored["common"], live["common"])
    problems = {where: said for where, said in problems.items() if said}
    assert not problems, f"run `make params`: {json.dumps(problems, indent=1)}"
    assert live == stored, "run `make params`: the summaries or the format changed"


def test_the_page_is_the_stored_declarations_and_names_every_parameter() -> None:
    data = load(DATA)
    page = PAGE.read_text()
    assert page == markdown(data), "run `make params`: doc/reference/parameters.md is not generated from the data"
    for executable, node in data["executables"].items():
        section = page.split(f"\n## {executable}\n", 1)[1].split("\n## ", 1)[0]
        for entry in node["parameters"]:
            assert f"| `{entry['name']}` |" in section, (executable, entry["name"])
    assert sum(len(node["parameters"]) for node in data["executables"].values()) > 100
