"""`make docs` holds: doc/ builds with Sphinx and MyST, every warning an error (a broken link or anchor,
a page in no table of contents, a module autodoc cannot import), and without rclpy: the API reference
documents only the layers below the nodes. The picture the README and the index open with is what its
script draws.

Measured: the build takes 19-37 s on the 2-core machine, quiet to loaded (10-17 s of CPU).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from improper_ros.nodes.parameter_text import EXECUTABLES

REPO = Path(__file__).resolve().parents[1]
DOC = REPO / "doc"
# rclpy made unimportable (as uninstalled) before Sphinx starts: autodoc then fails on any module needing it
BUILD = """import sys
sys.modules["rclpy"] = None
from sphinx.cmd.build import main
sys.exit(main(sys.argv[1:]))
"""


def test_the_docs_build_without_a_warning_and_without_rclpy(tmp_path: Path) -> None:
    out = tmp_path / "html"
    done = subprocess.run([sys.executable, "-c", BUILD, "-W", "--keep-going", "-q", "-b", "html", str(DOC), str(out)],
                          cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-5000:]
    pages = {path.relative_to(DOC).with_suffix(".html") for path in DOC.rglob("*") if path.suffix in (".md", ".rst")}
    assert pages and all((out / page).is_file() for page in pages), sorted(p for p in pages if not (out / p).is_file())
    reference = (out / "reference" / "parameters.html").read_text()
    assert all(f'id="{executable.replace("_", "-")}"' in reference for executable in EXECUTABLES)
    core = (out / "reference" / "api" / "core.html").read_text()
    assert 'id="improper_ros.core.acil.ACIL"' in core  # autodoc ran: a documented class, not an empty page
    assert (out / "_images" / "mixer_graph.svg").is_file()


def test_the_picture_is_what_its_script_draws() -> None:
    sys.path.insert(0, str(DOC / "figures"))
    try:
        import make_mixer_graph
    finally:
        sys.path.pop(0)
    assert (DOC / "figures" / "mixer_graph.svg").read_text() == make_mixer_graph.svg()
