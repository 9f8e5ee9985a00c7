"""Under CI=true a dependency the README's set-up installs never turns into a skip.

Every test file that needs rclpy is collected in a subprocess with rclpy blocked (sys.modules[name] =
None makes its import fail as an uninstalled module's would): under CI=true each file is a collection
error, without CI each is skipped and says why. The multi-host test, with no `ip` on PATH, fails under
CI=true and skips elsewhere. No test file skips by `importorskip`, and only the real `launch`/`ros2`
CLI (not on PyPI) and the requirements helper itself may skip.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

TEST_DIR = Path(__file__).parent
BLOCKER = '''import sys
for name in "{modules}".split(","):
    sys.modules[name] = None  # `import name` now raises ImportError
'''
SKIP_ALLOWED = {
    "requirements.py",  # the helper: skips only outside CI
    "test_launch_files_declare_arguments_and_nodes.py",  # launch/launch_ros and ros2cli are not on PyPI
    "test_bag_reads_real_ros2_fixtures.py",  # fails under CI itself (test_bag_fixtures_missing_fail_under_ci)
}


def _files_requiring(module: str) -> list[Path]:
    return sorted(p for p in TEST_DIR.glob("test_*.py") if f'require("{module}")' in p.read_text())


def _pytest(tmp_path: Path, files: list[Path], ci: bool, blocked: str = "", path: str | None = None,
            collect_only: bool = True) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    if ci:
        env["CI"] = "true"
    args = [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider"]
    if blocked:
        (tmp_path / "block_modules.py").write_text(BLOCKER.format(modules=blocked))
        env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env.get("PYTHONPATH", "")])
        args += ["-p", "block_modules"]
    if path is not None:
        env["PATH"] = path
    if collect_only:
        args.append("--collect-only")
    return subprocess.run([*args, *map(str, files)], capture_output=True, text=True, env=env, cwd=TEST_DIR,
                          check=False, timeout=240)


def test_without_rclpy_every_file_needing_it_fails_under_ci_and_skips_locally(tmp_path: Path) -> None:
    """Measured (loaded 2-core VM): 19 files; the two collections took 21 s together."""
    files = _files_requiring("rclpy")
    assert len(files) >= 19, "the rclpy tests moved away from require()"
    under_ci = _pytest(tmp_path, files, ci=True, blocked="rclpy")
    assert under_ci.returncode != 0, under_ci.stdout
    assert f"{len(files)} errors" in under_ci.stdout, under_ci.stdout[-3000:]
    assert "rclpy does not import" in under_ci.stdout and "CI=true" in under_ci.stdout
    assert "skipped" not in under_ci.stdout

    local = _pytest(tmp_path, files, ci=False, blocked="rclpy")
    assert local.returncode in (0, 5), local.stdout[-3000:]  # 5: nothing left to run, every file skipped
    assert "error" not in local.stdout.lower(), local.stdout[-3000:]
    assert f"SKIPPED [{len(files)}]" in local.stdout, local.stdout[-3000:]
    assert "rclpy does not import" in local.stdout


def test_the_multi_host_test_fails_under_ci_without_network_namespaces(tmp_path: Path) -> None:
    """No `ip` on PATH: namespaces_unavailable() names it; under CI=true all three tests error (16 s here)."""
    test = [TEST_DIR / "test_queue_graph_runs_across_three_hosts.py"]
    empty = tmp_path / "bin"
    empty.mkdir()
    under_ci = _pytest(tmp_path, test, ci=True, path=str(empty), collect_only=False)
    assert under_ci.returncode == 1, under_ci.stdout[-3000:]
    assert "3 errors" in under_ci.stdout and "`ip` is not installed" in under_ci.stdout, under_ci.stdout[-3000:]
    local = _pytest(tmp_path, test, ci=False, path=str(empty), collect_only=False)
    assert local.returncode == 0, local.stdout[-3000:]
    assert "3 skipped" in local.stdout and "`ip` is not installed" in local.stdout


def test_no_test_skips_a_dependency_the_readme_installs() -> None:
    sources = {p.name: p.read_text() for p in TEST_DIR.glob("*.py") if p.name != Path(__file__).name}
    assert not [name for name, text in sources.items() if "pytest.importorskip(" in text]
    skipping = {name for name, text in sources.items() if re.search(r"pytest\.skip\(|skipif\(|mark\.skip\b", text)}
    assert skipping <= SKIP_ALLOWED, skipping - SKIP_ALLOWED
