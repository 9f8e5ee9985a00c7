"""Sphinx configuration of improper_ros's documentation, laid out as rosdoc2 expects (doc/conf.py).

`make docs` builds it into build/docs with every warning an error. rosdoc2 copies doc/ into a folder
of its own and runs this file from a wrapping conf.py (exec), which sets the version from package.xml
and mocks the dependencies that do not import; so nothing here relies on __file__ or on doc/'s place,
except that `make docs` documents the source tree beside it. Pages are Markdown (MyST). The API
reference imports the package without rclpy: every layer it documents sits below the nodes.
"""

import importlib
import pkgutil
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.ext.autodoc.mock import mock
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

project = "improper_ros"
author = "improper_ros developers"
copyright = "improper_ros developers, Apache-2.0"
extensions = ["myst_parser", "sphinx.ext.autodoc"]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build"]
myst_heading_anchors = 3  # [text](page.md#a-heading) links, as on GitHub
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_inherit_docstrings = False  # gymnasium's own docstrings are gymnasium's to document
html_theme = "alabaster"
html_title = "improper_ros"


class PackageModules(SphinxDirective):
    """```{package-modules} improper_ros.core```: a section per module of the package, its members by autodoc.

    Modules are listed from the package itself, so a new module appears without editing a page."""

    required_arguments = 1

    def run(self) -> list[nodes.Node]:
        with mock(self.config.autodoc_mock_imports):  # what rosdoc2 mocks, this import needs mocked too
            package = importlib.import_module(self.arguments[0])
        lines = []
        for module in sorted(info.name for info in pkgutil.iter_modules(package.__path__, package.__name__ + ".")):
            lines += [module, "-" * len(module), "", f".. automodule:: {module}", "   :members:", ""]
        container = nodes.section()
        nested_parse_with_titles(self.state, StringList(lines, source=self.get_source_info()[0]), container)
        return container.children


def docstring_as_written(app, what, name, obj, options, lines: list[str]) -> None:
    """The package's docstrings are plain text (|x| for a norm, indented continuations, `code`), not
    reStructuredText: shown as written, so no docstring can break the build."""
    if lines:
        lines[:] = ["::", "", *("    " + line for line in lines), ""]


def setup(app):
    root = Path(app.srcdir).parent
    if (root / "package.xml").is_file():  # `make docs`: document this source tree, not an older install
        sys.path.insert(0, str(root))
        app.config.release = app.config.version = ET.parse(root / "package.xml").getroot().findtext("version")
    app.add_directive("package-modules", PackageModules)
    app.connect("autodoc-process-docstring", docstring_as_written)
