"""Dependencies the README's set-up installs: missing, their tests fail under CI=true and skip elsewhere.

`pytest.importorskip` turned a broken install into a green run; `require` skips only outside CI (a
developer's partial venv), and under CI=true fails with the module and the reason it did not import.
Only what is not on PyPI (the real `launch` / `ros2` CLI) may skip under CI, with its own reason.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

import pytest


def under_ci() -> bool:
    """CI=true (or 1, yes): every dependency the README installs must be there."""
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


def unavailable(reason: str) -> None:
    """Fail under CI, skip elsewhere: something the README's set-up provides is missing (`reason`)."""
    if under_ci():
        pytest.fail(f"{reason}; CI=true, and the README's set-up provides it", pytrace=False)
    pytest.skip(reason, allow_module_level=True)


def require(module: str) -> ModuleType:
    """The imported module; if it does not import, `unavailable` (a module-level call stops collection)."""
    try:
        return importlib.import_module(module)
    except ImportError as error:
        unavailable(f"{module} does not import ({error})")
        raise  # unreachable: unavailable() always raises
