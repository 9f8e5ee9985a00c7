"""The nodes' declared parameters as text: an executable's `--help`, and the reference page.

Both come from declared_parameters.json, which declared_parameters.py writes from the nodes
themselves (`make params`), so neither repeats a declaration by hand. Nothing here imports rclpy:
`--help` must answer without starting ROS.
"""

from __future__ import annotations

import json
import re
import textwrap
from pathlib import Path
from typing import Any

# the installed executables (setup.py's EXECUTABLES): ros2 run improper_ros <exe> runs <exe>_node
EXECUTABLES = ("mixer", "queue_sim", "queue_controller", "cartpole_sim", "lqr_controller", "recorder", "replay",
               "diffdrive_sim", "path_follower")
FORMAT = "improper_ros/declared_parameters/1"
DATA = Path(__file__).with_name("declared_parameters.json")
WIDTH = 100


def load(path: Path = DATA) -> dict[str, Any]:
    data = json.loads(path.read_text())
    if data.get("format") != FORMAT:
        raise ValueError(f"{path} is not {FORMAT} data")
    return data


def format_value(value: Any) -> str:
    """A parameter value as a user writes it after -p name:= (strings quoted, lists bracketed)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, list):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    return repr(value)


def _number(value: float) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def allowed(entry: dict[str, Any]) -> str:
    """The range (with its step) and the additional constraints, as `ros2 param describe` shows them."""
    words = []
    if entry["range"]:
        low, high, step = entry["range"]
        words.append(f"[{_number(low)}, {_number(high)}]" + (f" in steps of {_number(step)}" if step else ""))
    if entry["constraints"]:
        words.append(entry["constraints"])
    return "; ".join(words)


def default_text(entry: dict[str, Any]) -> str:
    """The default; per variant where the variant sets it; 'from the file' for a parameter a file names."""
    if entry.get("from_file"):
        return "from the file"
    if entry.get("required"):
        return "none: required"
    if "variant_defaults" in entry:
        return "; ".join(f"{variant}: {format_value(value)}" for variant, value in entry["variant_defaults"].items())
    return "unset" if entry["default"] is None else format_value(entry["default"])


# --- --help ------------------------------------------------------------------------------------------------
def help_text(executable: str, data: dict[str, Any] | None = None) -> str:
    """What `<executable> --help` prints: usage, what the node is, every parameter."""
    data = data or load()
    node = data["executables"][executable]
    lines = [
        f"usage: ros2 run improper_ros {executable} [--ros-args [-p NAME:=VALUE]... [--params-file FILE] "
        "[-r FROM:=TO]...]",
        "",
        *textwrap.wrap(f"{executable}: {node['summary']}", WIDTH),
        "",
        "parameters (read-only ones are set at start-up; the others also with `ros2 param set`):",
    ]
    for entry in node["parameters"] + data["common"]:
        facts = [entry["type"], f"default {default_text(entry)}"]
        if allowed(entry):
            facts.append(f"allowed {allowed(entry)}")
        if entry["read_only"]:
            facts.append("read-only")
        lines.append(f"  {entry['name']} ({', '.join(facts)})")
        if entry["description"]:
            lines += textwrap.wrap(entry["description"], WIDTH, initial_indent=" " * 6, subsequent_indent=" " * 6)
    lines += ["", "reference: doc/reference/parameters.md in the package's source"]
    return "\n".join(lines) + "\n"


# --- the reference page ------------------------------------------------------------------------------------
def _cell(text: str) -> str:
    """Table-cell Markdown: `|` escaped, and outside code spans `<` and `*` too (HTML, emphasis)."""
    parts = text.replace("|", "\\|").split("`")
    for i in range(0, len(parts), 2):
        parts[i] = re.sub(r"([<*])", r"\\\1", parts[i])
    return "`".join(parts)


def _table(entries: list[dict[str, Any]]) -> list[str]:
    rows = ["| parameter | type | default | allowed | read-only | description |", "|---|---|---|---|---|---|"]
    for entry in entries:
        default = default_text(entry)
        rows.append("| " + " | ".join([
            f"`{entry['name']}`",
            entry["type"],
            default if entry.get("from_file") or entry.get("required") else f"`{default}`",
            _cell(allowed(entry)),
            "yes" if entry["read_only"] else "no",
            _cell(entry["description"]),
        ]) + " |")
    return rows


def markdown(data: dict[str, Any]) -> str:
    """doc/reference/parameters.md: one table per executable, then the parameters rclpy gives every node."""
    lines = [
        "# Parameter reference",
        "",
        "<!-- generated by `make params` from what the nodes declare; do not edit by hand -->",
        "",
        "Every parameter each executable's node declares, read from the node itself (`make params` starts",
        "each one and writes this page; `test/test_parameter_reference_matches_the_nodes.py` fails when the",
        "page and the nodes differ). `<executable> --help` prints the same. Read-only parameters are set at",
        "start-up (`--ros-args -p name:=value` or `--params-file`); the others can also be changed live",
        "with `ros2 param set`, and a change the node refuses is answered with the reason.",
        "",
    ]
    for executable, node in data["executables"].items():
        lines += [f"## {executable}", "", _cell(node["summary"]), "", *_table(node["parameters"]), ""]
    lines += [
        "## Every node",
        "",
        "rclpy declares these on every node above (`use_sim_time`: follow `/clock` instead of the wall clock).",
        "",
        *_table(data["common"]),
        "",
    ]
    return "\n".join(lines)
