"""Under CI=true the real-bag fixture tests fail when ../shared/fixtures is missing; locally they skip."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

TEST = Path(__file__).with_name("test_bag_reads_real_ros2_fixtures.py")


def _run(tmp_path: Path, ci: str | None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    env["IMPROPER_ROS_FIXTURES"] = str(tmp_path / "no-fixtures-here")
    if ci is not None:
        env["CI"] = ci
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(TEST)],
                          capture_output=True, text=True, env=env, cwd=TEST.parent, check=False, timeout=120)


def test_missing_fixtures_fail_under_ci_and_skip_locally(tmp_path: Path) -> None:
    under_ci = _run(tmp_path, "true")
    assert under_ci.returncode == 1, under_ci.stdout
    assert "10 errors" in under_ci.stdout and "CI=true, so they must be there" in under_ci.stdout  # every test
    local = _run(tmp_path, None)
    assert local.returncode == 0, local.stdout
    assert "skipped" in local.stdout and "failed" not in local.stdout
