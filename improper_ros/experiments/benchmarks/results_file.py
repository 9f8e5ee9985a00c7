"""What every bench script does with its results: write them as JSON (the section's source, see
registry.py) and, asked with --markdown, print the section rendered from an earlier JSON."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any


def write_results(path: Path | None, data: Any, *, announce: bool = False) -> None:
    """Write `data` to `path` as indented JSON (nothing when `path` is None), making its folder."""
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1))
    if announce:
        print(f"wrote {path}")


def add_output_arguments(parser: argparse.ArgumentParser, *, markdown: bool = True) -> None:
    """--json (where the results go) and, with `markdown`, --markdown (render an earlier JSON and stop)."""
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    if markdown:
        parser.add_argument("--markdown", type=Path, default=None, help="print the section rendered from this JSON")


def printed_markdown(args: argparse.Namespace, lines: Callable[[Any], list[str]]) -> bool:
    """With --markdown FILE: print the section `lines` renders from FILE and say so (the script then stops)."""
    if getattr(args, "markdown", None) is None:
        return False
    print("\n".join(lines(json.loads(args.markdown.read_text()))))
    return True


def script_main(doc: str, add_arguments: Callable[[argparse.ArgumentParser], None],
                main_from_args: Callable[[argparse.Namespace], int]) -> int:
    """A bench script that is a thin wrapper of an experiments module's add_arguments/main_from_args."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    add_arguments(parser)
    return main_from_args(parser.parse_args())
