"""The README is a front door: short, the two commands first, every executable named, and every link it
has leads to a file of the repository (test_shipped_mixer_configs_start.py starts the mixer on its YAML).

The rest of what a user needs lives in doc/ (the docs build checks its own links, warnings as errors).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()


def _setup_executables() -> tuple[str, ...]:
    tree = ast.parse((REPO / "setup.py").read_text())
    assignment = next(node for node in tree.body if isinstance(node, ast.Assign)
                      and any(getattr(target, "id", "") == "EXECUTABLES" for target in node.targets))
    return tuple(ast.literal_eval(assignment.value))


def test_the_readme_is_short_and_opens_with_the_two_commands() -> None:
    assert len(README.splitlines()) <= 200
    first_block = re.search(r"```(\w*)\n(.*?)```", README, re.S)
    assert first_block and first_block.group(1) == "sh"
    commands = [line.split("#")[0].strip() for line in first_block.group(2).splitlines()]
    assert commands == ["make demo", "make test"]
    makefile = (REPO / "Makefile").read_text()
    assert re.search(r"^demo: .*\n\t.*improper-ros demo queue", makefile, re.M)
    assert re.search(r"^test: .*\n\t.*pytest -q test$", makefile, re.M)
    assert "make test" in (REPO / ".ci" / "run").read_text()


def test_the_executables_line_names_every_installed_executable() -> None:
    line = README.split("Executables: ", 1)[1].split(";", 1)[0]
    named = re.findall(r"`(\w+)`", line)
    assert sorted(named) == sorted(_setup_executables()), named


def test_every_relative_link_leads_to_a_file_of_the_repository() -> None:
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README)
    assert len(links) >= 20
    missing = [link for link in links if not link.startswith("http") and not (REPO / link).exists()]
    assert not missing, missing
