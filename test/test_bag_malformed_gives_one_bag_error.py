"""Every malformed or hostile bag gives one BagError line, and no file outside the bag is opened.

36 cases (bag_cases.CASES): metadata.yaml that is a list, an integer, of wrong types anywhere,
with paths that are absolute, climb out with `..` or are symlinks leading out, YAML bombs; MCAP
chunks of compressed zeros, chunks lying about their size, truncated and garbage MCAP; truncated,
garbage and hostile sqlite3 files (an endless view, an integer `data` of a terabyte, a WAL
symlinked out). Each goes through `bag_info` under an audit hook (sys.addaudithook: 'open' and
'sqlite3.connect'; sqlite's own opens of a WAL are C calls it cannot see) that records every path
opened, and through the `improper-ros bag info` and `improper-ros evaluate` commands (in-process
main(), stderr captured): exit 1 and exactly one `error:` line (evaluate: one `warning:` in its
report's JSON for damaged storage, whose salvaged part it reports).
test_the_audit_hook_sees_an_opened_file_outside first shows the hook catching an outside open.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from bag_cases import CASES, write_bag

from improper_ros import cli
from improper_ros.bag.errors import BagError
from improper_ros.bag.reader import bag_info
from improper_ros.bag.storage_mcap import McapFile

_opened: list[str] | None = None  # the paths opened while recording; None: not recording
# what the interpreter opens for itself (a lazily imported module): not the bag layer's doing
_INTERPRETER = tuple({str(Path(p).resolve()) for p in (sys.prefix, sys.base_prefix, sys.exec_prefix)})


def _audit(event: str, args: tuple) -> None:
    if _opened is not None and event in ("open", "sqlite3.connect") and args and isinstance(args[0], str | bytes):
        _opened.append(args[0] if isinstance(args[0], str) else args[0].decode(errors="replace"))


sys.addaudithook(_audit)  # cannot be removed: it records only inside `opened_during`


def opened_during(action) -> list[Path]:
    """The resolved paths `action()` opened (outside the interpreter's own files)."""
    global _opened
    _opened = []
    try:
        action()
    finally:
        paths, _opened = _opened, None
    resolved = [Path(p.removeprefix("file:").split("?")[0]).resolve() for p in paths]
    return [p for p in resolved if not str(p).startswith(_INTERPRETER)]


def test_the_audit_hook_sees_an_opened_file_outside(tmp_path: Path) -> None:
    outside = write_bag(tmp_path / "outside")
    file = next(outside.glob("*.mcap"))
    assert opened_during(lambda: list(McapFile(file).messages())) == [file.resolve()]
    sqlite_bag = write_bag(tmp_path / "sqlite", storage="sqlite3")
    assert next(sqlite_bag.glob("*.db3")).resolve() in opened_during(lambda: bag_info(sqlite_bag))


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_malformed_bag_is_one_bag_error_and_opens_nothing_outside(tmp_path: Path, case: str) -> None:
    write, phrase = CASES[case]
    path = write(tmp_path)
    folder = (path if path.is_dir() else path.parent).resolve()
    caught: list[BagError] = []

    def read() -> None:
        try:
            bag_info(path)
        except BagError as error:
            caught.append(error)

    outside = [p for p in opened_during(read) if not p.is_relative_to(folder)]
    assert outside == [], f"opened outside the bag: {outside}"
    assert len(caught) == 1, "a BagError, no other exception"
    assert phrase in str(caught[0]) and "\n" not in str(caught[0]), str(caught[0])


def _one_line(code: int, out: str, err: str) -> bool:
    """Exit 1 and one `error:` line; or (evaluate --json on damaged storage) the salvaged report
    with the damage as one line in its JSON."""
    lines = err.strip().splitlines()
    if lines:
        return code == 1 and len(lines) == 1 and lines[0].startswith("error: ")
    damage = json.loads(out).get("damage") or ""
    return code == 1 and damage.startswith(("/", "bag")) and "\n" not in damage


@pytest.mark.parametrize("command", [["bag", "info"], ["evaluate", "--out", "report", "--json"]])
def test_the_commands_print_one_error_line_for_every_case(tmp_path: Path, command: list[str],
                                                          capsys: pytest.CaptureFixture,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    results = {}
    for i, (case, (write, _)) in enumerate(sorted(CASES.items())):
        root = tmp_path / str(i)
        root.mkdir()
        code = cli.main([*command, str(write(root))])
        results[case] = (code, *capsys.readouterr())
    wrong = {case: result for case, result in results.items() if not _one_line(*result)}
    assert not wrong, wrong
    # bag info: an error for every case; evaluate: for the 24 bags it cannot open at all (measured),
    # the 12 with damaged storage get a salvaged report
    errors = sum(err.startswith("error: ") for _, _, err in results.values())
    assert errors == (len(CASES) if command[0] == "bag" else 24), results
