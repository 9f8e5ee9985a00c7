"""The README's "Python API" example, extracted from README.md and run exactly as printed.

Measured (the block run with the venv's python): the learned mixture puts 0.886 on `lean`, the
balancing policy, from 0.5; its mean return over 10 episodes is 313.1 (`centre` alone: 31.7).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def readme_example() -> str:
    text = (REPO / "README.md").read_text()
    section = text.split("## Python API\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert blocks, "the Python API section has no python block"
    return blocks[0]


def test_the_python_api_example_runs_as_printed_and_learns_the_balancing_policy() -> None:
    code = readme_example()
    assert len(code.strip().splitlines()) <= 12
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    mixture = re.search(r"learned mixture: \[([0-9.]+), ([0-9.]+)\]", done.stdout)
    mean_return = re.search(r"mean return: ([0-9.]+)", done.stdout)
    assert mixture and mean_return, done.stdout
    assert float(mixture.group(1)) > 0.75  # measured 0.886, from 0.5
    assert float(mean_return.group(1)) > 150.0  # measured 313.1
