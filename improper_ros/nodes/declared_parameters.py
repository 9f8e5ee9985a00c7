"""What every executable's node declares, read from the node itself: the data of `--help` and of the
parameter reference (doc/reference/parameters.md).

Each node is started for real (rclpy.init, its constructor, no spinning) in a scratch folder, and
its parameters are read back through the same calls `ros2 param describe` and `ros2 param get`
answer from: name, type, default, ranges, additional constraints, read-only, description. So the
data is what the node declares, whatever helper declared it. Some declarations depend on what the
node is started with, and are read from extra starts (STARTS): the mixer's learner defaults follow
`variant` (read again with `variant:=paper`), and its twist_mux inputs and locks exist only when a
file names them (read with one of each, shown as `topics.<name>.*`, `locks.<name>.*`).

`python -m improper_ros.nodes.declared_parameters --write` (`make params`) writes the JSON that
`--help` reads (parameter_text.DATA) and the reference page; `--check` fails when either differs
from what the nodes declare now (test/test_parameter_reference_matches_the_nodes.py runs it).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import inspect
import json
import os
import sys
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node

from improper_ros.nodes import parameter_text
from improper_ros.nodes.parameter_text import EXECUTABLES, FORMAT

TYPE_NAMES = {value: name.removeprefix("PARAMETER_").lower() for name, value in vars(ParameterType).items()
              if name.startswith("PARAMETER_") and isinstance(value, int)}
INPUT, LOCK = "input_name", "lock_name"  # stand-ins for <name> in the extra start's topics.* and locks.*
# executable -> {start name: ROS arguments}; the first start gives the defaults
STARTS: dict[str, dict[str, list[str]]] = {
    "mixer": {
        "robust": [],
        "paper": ["-p", "variant:=paper"],
        "twist_mux": ["-p", f"topics.{INPUT}.topic:=input_topic", "-p", f"topics.{INPUT}.timeout:=0.5",
                      "-p", f"topics.{INPUT}.priority:=10", "-p", f"locks.{LOCK}.topic:=lock_topic",
                      "-p", f"locks.{LOCK}.timeout:=0.0", "-p", f"locks.{LOCK}.priority:=255"],
    },
}
VARIANT_STARTS = {"mixer": ("paper",)}  # starts that differ from the first by `variant` only
# executable -> {parameter that has no usable default: a stand-in value its check takes in the scratch folder}
REQUIRED = {"replay": {"bag": "."}}


def node_class(executable: str) -> type[Node]:
    """The node class improper_ros.nodes.<executable>_node defines."""
    module = importlib.import_module(f"improper_ros.nodes.{executable}_node")
    classes = [c for _, c in inspect.getmembers(module, inspect.isclass)
               if c.__module__ == module.__name__ and issubclass(c, Node)]
    if len(classes) != 1:
        raise LookupError(f"{module.__name__} defines {len(classes)} node classes, expected one")
    return classes[0]


def summary(executable: str) -> str:
    """The first line of the node module's docstring, without a leading '<executable>: '."""
    module = importlib.import_module(f"improper_ros.nodes.{executable}_node")
    return (module.__doc__ or "").strip().splitlines()[0].removeprefix(f"{executable}: ")


@contextlib.contextmanager
def _in_scratch_folder() -> Iterator[None]:
    """The recorder creates its default `output` folder where it starts: start it where nothing is."""
    before = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="declared-parameters-") as folder:
        os.chdir(folder)
        try:
            yield
        finally:
            os.chdir(before)


def _range(descriptor: ParameterDescriptor) -> list[float] | None:
    ranges = list(descriptor.floating_point_range) + list(descriptor.integer_range)
    return [ranges[0].from_value, ranges[0].to_value, ranges[0].step] if ranges else None


def _value(node: Node, name: str) -> Any:
    try:
        value = node.get_parameter(name).value
    except ParameterUninitializedException:
        return None  # declared with a type and no value: unset
    return value.tolist() if hasattr(value, "tolist") else value


def read_declarations(node: Node) -> list[dict[str, Any]]:
    """Every parameter of `node`, in declaration order, as stored in the JSON."""
    names = list(node.list_parameters([], 0).names)
    entries = []
    for name, descriptor in zip(names, node.describe_parameters(names), strict=True):
        entries.append({
            "name": name,
            "type": TYPE_NAMES.get(descriptor.type, "not_set"),
            "default": _value(node, name),
            "range": _range(descriptor),
            "constraints": descriptor.additional_constraints,
            "read_only": bool(descriptor.read_only),
            "description": descriptor.description,
        })
    return entries


def start_and_read(make_node: type[Node], ros_arguments: Sequence[str]) -> list[dict[str, Any]]:
    """Start the node with `ros_arguments` (rclpy.init, constructor), read its declarations, stop it."""
    rclpy.init(args=["declared_parameters", "--ros-args", *ros_arguments] if ros_arguments else [])
    try:
        with _in_scratch_folder():
            node = make_node()
            try:
                return read_declarations(node)
            finally:
                node.destroy_node()
    finally:
        rclpy.try_shutdown()


def _as_placeholder(entry: dict[str, Any]) -> dict[str, Any]:
    """topics.input_name.topic -> topics.<name>.topic: a parameter a file names, not a default."""
    renamed = {key: value.replace(INPUT, "<name>").replace(LOCK, "<name>") if isinstance(value, str) else value
               for key, value in entry.items()}
    return {**renamed, "default": None, "from_file": True}


def declarations(executable: str) -> list[dict[str, Any]]:
    """The executable's own parameters (rclpy's are in `common_declarations`), from all its starts."""
    make_node = node_class(executable)
    starts = STARTS.get(executable, {"default": []})
    required = REQUIRED.get(executable, {})
    given = [argument for name, value in required.items() for argument in ("-p", f"{name}:={value}")]
    read = {start: start_and_read(make_node, [*given, *arguments]) for start, arguments in starts.items()}
    first, *others = starts
    entries = [{**entry, "default": None, "required": True} if entry["name"] in required else dict(entry)
               for entry in read[first]]
    by_name = {entry["name"]: entry for entry in entries}
    variants = VARIANT_STARTS.get(executable, ())
    for start in others:
        if start in variants:  # the same parameters, other defaults (but for the one the start sets)
            set_here = {argument.split(":=")[0] for argument in starts[start] if ":=" in argument}
            for entry in read[start]:
                mine = by_name[entry["name"]]
                if entry["name"] not in set_here and entry["default"] != mine["default"]:
                    mine.setdefault("variant_defaults", {first: mine["default"]})[start] = entry["default"]
        else:  # parameters that exist only when a file names them
            entries += [_as_placeholder(entry) for entry in read[start] if entry["name"] not in by_name]
    common = {entry["name"] for entry in common_declarations()}
    return [entry for entry in entries if entry["name"] not in common]


def common_declarations() -> list[dict[str, Any]]:
    """What rclpy declares on every node (use_sim_time, ...), read from a bare node."""

    class BareNode(Node):
        def __init__(self) -> None:
            super().__init__("bare")

    return start_and_read(BareNode, [])


def collect() -> dict[str, Any]:
    """The whole data: every executable's summary and parameters, and rclpy's common ones."""
    return {
        "format": FORMAT,
        "written_by": "make params (python -m improper_ros.nodes.declared_parameters --write)",
        "common": common_declarations(),
        "executables": {exe: {"summary": summary(exe), "parameters": declarations(exe)} for exe in EXECUTABLES},
    }


def dumps(data: dict[str, Any]) -> str:
    return json.dumps(data, indent=1, sort_keys=False) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m improper_ros.nodes.declared_parameters", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help="write the JSON and the reference page")
    mode.add_argument("--check", action="store_true", help="exit 1 when either differs from the nodes")
    parser.add_argument("--json", type=Path, default=parameter_text.DATA, help="default: %(default)s")
    parser.add_argument("--markdown", type=Path, default=Path("doc/reference/parameters.md"),
                        help="default: %(default)s")
    options = parser.parse_args(argv)
    data = collect()
    wanted = {options.json: dumps(data), options.markdown: parameter_text.markdown(data)}
    if options.write:
        for path, text in wanted.items():
            path.write_text(text)
            print(f"wrote {path}")
        return 0
    stale = [str(path) for path, text in wanted.items() if not path.is_file() or path.read_text() != text]
    for path in stale:
        print(f"{path} differs from what the nodes declare: run `make params`", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
