"""A `rosdep check` without the network: every dependency key in package.xml is one rosdep resolves
for Jazzy (the list in test/rosdep_keys.yaml, copied from ros/rosdistro at the commit it names), and
every third-party module the package imports is provided by a key package.xml declares.

`rosdep install --from-paths src` fails on the first key it cannot locate (this package had
`python3-pybullet`, whose key is `python3-pybullet-pip`), and a missing key only shows on a machine
that lacks the module; both are caught here.
"""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
KEYS = yaml.safe_load((REPO / "test" / "rosdep_keys.yaml").read_text())
RUN_TAGS = ("depend", "exec_depend", "buildtool_depend", "build_depend")


def _declared() -> dict[str, set[str]]:
    root = ET.parse(REPO / "package.xml").getroot()
    declared: dict[str, set[str]] = {}
    for element in root:
        if element.tag.endswith("depend"):
            declared.setdefault(element.tag, set()).add(element.text.strip())
    return declared


def _third_party_imports(paths: list[Path], local: set[str]) -> dict[str, str]:
    """Top-level module -> one file importing it, for modules neither stdlib nor local."""
    found: dict[str, str] = {}
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top not in sys.stdlib_module_names and top not in local and top != "__future__":
                    found.setdefault(top, str(path.relative_to(REPO)))
    return found


def test_every_package_xml_key_resolves() -> None:
    known = set(KEYS["system"]) | set(KEYS["ros_packages"])
    unknown = {key for keys in _declared().values() for key in keys} - known
    assert not unknown, f"keys rosdep cannot locate (not in rosdistro at {KEYS['source']['commit'][:8]}): {unknown}"


def test_every_imported_module_has_a_declared_key() -> None:
    declared = _declared()
    runtime = set().union(*(declared.get(tag, set()) for tag in RUN_TAGS))
    everything = set().union(*declared.values())
    package_files = [*(REPO / "improper_ros").rglob("*.py"), *(REPO / "launch").glob("*.py"), REPO / "setup.py"]
    # the docs' conf.py and figure script too: what rosdoc2 needs must be a key package.xml declares
    test_files = [*(REPO / "test").glob("*.py"), *(REPO / "bench").glob("*.py"), *(REPO / "doc").rglob("*.py")]
    local = {"improper_ros", *(p.stem for p in test_files)}
    for modules, allowed, what in (
        (_third_party_imports(package_files, local), runtime, "exec_depend/buildtool_depend"),
        (_third_party_imports(test_files, local), everything, "a depend of any kind"),
    ):
        unmapped = {m: f for m, f in modules.items() if m not in KEYS["imports"] and m not in KEYS["pip_only"]}
        assert not unmapped, f"imports with no key in test/rosdep_keys.yaml: {unmapped}"
        missing = {m: KEYS["imports"][m] for m in modules if m in KEYS["imports"] and KEYS["imports"][m] not in allowed}
        assert not missing, f"package.xml lacks {what} for these imports (module: key): {missing}"


def test_pip_only_modules_are_never_imported_by_a_node() -> None:
    """A module rosdep cannot install must not be one a ROS executable needs."""
    nodes = _third_party_imports(list((REPO / "improper_ros" / "nodes").rglob("*.py")), {"improper_ros"})
    assert not set(nodes) & set(KEYS["pip_only"])
    assert "distributed" in _third_party_imports(list((REPO / "improper_ros").rglob("*.py")), {"improper_ros"})


def test_the_keys_named_in_the_issue() -> None:
    keys = _declared()["exec_depend"]
    assert {"ament_index_python", "builtin_interfaces", "rosidl_runtime_py", "python3-pybullet-pip"} <= keys
    assert "python3-pybullet" not in keys
