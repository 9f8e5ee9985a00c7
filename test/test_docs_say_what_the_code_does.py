"""Statements in the README, the docs (doc/) and the core's docstrings that the code could contradict,
checked against it."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

from improper_ros.core import acil, acil_addons
from improper_ros.experiments.paper.cartpole_operating_points import PAPER_DELTA, PAPER_STD

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()
DOC = REPO / "doc"
PAGES = {path.relative_to(REPO).as_posix(): path.read_text() for path in sorted(DOC.rglob("*.md"))}
MIGRATION = "## Migrating from locks, lock_timeout and fallback_controller"
NUMBERS = {"four": 4, "five": 5, "six": 6}


def test_the_cartpole_guide_states_the_deltas_size_against_the_papers() -> None:
    ratio = re.search(r"is (\d+)x\s+the paper's (\d\.\d+)", PAGES["doc/guides/cartpole.md"])
    assert ratio, "doc/guides/cartpole.md no longer compares the table's Delta with the paper's"
    assert float(ratio.group(2)) == PAPER_STD
    assert int(ratio.group(1)) == round(PAPER_DELTA.scale / PAPER_STD)


def test_the_hook_point_count_is_the_same_in_acil_and_its_addons() -> None:
    steps = inspect.getsource(acil.ACIL._critic_step) + inspect.getsource(acil.ACIL._actor_step)
    hooks = [name for name, _ in inspect.getmembers(acil_addons.Addon, inspect.isfunction)
             if f"addon.{name}(" in steps]  # the points of the two steps, not the bookkeeping (resize, ...)
    said = [re.search(r"(\w+) named points", module.__doc__).group(1) for module in (acil, acil_addons)]
    assert [NUMBERS[word] for word in said] == [len(hooks)] * 2, (said, hooks)


def test_no_page_names_a_removed_parameter_as_current() -> None:
    """fallback_controller is refused at start-up; only the twist_mux guide's migration section may name it
    as a setting, and the mixer's refusal points there."""
    from improper_ros.nodes.arbitration_parameters import MIGRATION as POINTER

    guide = "doc/guides/twist_mux.md"
    assert MIGRATION in PAGES[guide] and guide in POINTER and MIGRATION.removeprefix("## ") in POINTER
    for name, text in {"README.md": README, **PAGES}.items():
        current = text.split(MIGRATION)[0] if name == guide else text
        assert "fallback_controller`'s" not in current, name
        assert "forwards the `fallback_controller`" not in text, name
        assert "default to the core's `ACILConfig`" not in text, name
