"""BENCHMARKS.md is the registry's, whole: every registered bench has its section, every section names the
command that wrote it (or the one that writes its missing JSON), and nothing else stands in the file.
`improper-ros bench --run` runs a bench's command and renders its section from the JSON it wrote."""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import shlex
from pathlib import Path

import pytest

from improper_ros.experiments.benchmarks import document
from improper_ros.experiments.benchmarks.registry import BENCHES, Bench, named
from improper_ros.experiments.cli import bench as bench_cli
from improper_ros.experiments.trials.tasks import named as importable

CHECKOUT = Path(__file__).resolve().parents[1]
SOURCE = re.compile(r"^(From `(?P<json>[^`]+)`, written by `(?P<command>[^`]+)`\.|"
                    r"Not measured: `(?P<missing>[^`]+)` is missing; `(?P<writer>[^`]+)` writes it)", re.M)


def _sections(text: str) -> dict[str, str]:
    return {part.split("\n", 1)[0]: part for part in text.split("\n## ")[1:]}


def test_every_bench_has_a_renderer_a_command_that_writes_its_json_and_a_title_of_its_own() -> None:
    assert len({b.title for b in BENCHES}) == len(BENCHES)
    for bench in BENCHES:
        assert callable(importable(bench.renderer)), bench.renderer
        words = shlex.split(bench.command)
        assert bench.json in words or str(Path(bench.json).parent) in words, f"{bench.command} names no {bench.json}"
        assert words[0] == "improper-ros" or (CHECKOUT / words[0]).is_file(), words[0]


def test_benchmarks_md_has_every_registered_section_each_naming_its_command_and_nothing_else() -> None:
    sections = _sections((CHECKOUT / "BENCHMARKS.md").read_text())
    assert list(sections) == [b.title for b in BENCHES]  # all of them, in the registry's order, no others
    for bench in BENCHES:
        source = SOURCE.search(sections[bench.title])
        assert source is not None, f"section {bench.title!r} names no command"
        assert bench.json in (source["json"], source["missing"])
        command = source["command"] or source["writer"]
        script = shlex.split(command)[0 if not command.startswith("python ") else 1]
        assert script == shlex.split(bench.command)[0], f"{bench.title}: {command}"


def test_a_missing_unreadable_or_foreign_json_is_said_so_and_the_other_sections_still_render(tmp_path: Path) -> None:
    build = tmp_path / "build"
    build.mkdir()
    (build / "ticks.json").write_text(json.dumps({"nac": 1.0, "fixed": 2.0}))
    (build / "dwell.json").write_text("{not json")
    (build / "soak.json").write_text(json.dumps({"minutes": 1.0}))  # a JSON, not the soak's
    (build / "ablation.json").write_text(json.dumps([1, 2]))
    sections = _sections(document.render(tmp_path))
    assert list(sections) == [b.title for b in BENCHES]
    ticks = sections["In-process ticks/s (bench/core_ticks_per_second.py)"]
    assert "written by `bench/core_ticks_per_second.py --json build/ticks.json`" in ticks and "| fixed | 2 |" in ticks
    dwell = next(text for title, text in sections.items() if title.startswith("Dwell"))
    assert "Not shown: `build/dwell.json` is not what improper_ros.experiments.benchmarks.sections:dwell_lines " \
           "reads (ValueError: not JSON" in dwell
    soak = next(text for title, text in sections.items() if title.startswith("Soak"))
    assert "Not shown: `build/soak.json` is not what" in soak and "(KeyError: 'missed_fraction')" in soak
    assert "(ValueError: a JSON list, not an object)" in sections[BENCHES[0].title]
    robot = next(text for title, text in sections.items() if title.startswith("Robot"))
    assert "Not measured: `build/robot.json` is missing; `bench/robot_mixture.py --seeds 10 " \
           "--json build/robot.json` writes it (`make bench` runs it)." in robot


def _fake_bench(root: Path, exit_code: int, writes: bool) -> Bench:
    script = root / "bench" / "fake_bench.py"
    script.parent.mkdir(parents=True, exist_ok=True)
    write = ("import json, pathlib, sys\n"
             "pathlib.Path(sys.argv[2]).write_text(json.dumps({'nac': 3.0, 'fixed': 4.0}))\n") if writes else ""
    script.write_text(f"{write}raise SystemExit({exit_code})\n")
    ticks = next(b for b in BENCHES if b.json == "build/ticks.json")
    return dataclasses.replace(ticks, json="build/fake.json", command="bench/fake_bench.py --json build/fake.json")


def test_run_writes_the_json_with_the_registered_command_and_reports_one_that_wrote_none(tmp_path: Path) -> None:
    bench = _fake_bench(tmp_path, exit_code=1, writes=True)  # a bench may exit 1 on a missed target
    assert document.run([bench], tmp_path) == []
    section = "\n".join(document.section(bench, tmp_path))
    assert "From `build/fake.json`, written by `bench/fake_bench.py --json build/fake.json`." in section
    assert "| nac | 3 |" in section
    assert document.run([bench], tmp_path, missing_only=True) == []  # there: not run again
    (tmp_path / "build" / "fake.json").unlink()
    silent = _fake_bench(tmp_path, exit_code=0, writes=False)
    assert document.run([silent], tmp_path) == [silent.command]


def test_the_cli_lists_the_benches_and_refuses_an_unknown_one(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    parser = argparse.ArgumentParser(prog="improper-ros")
    bench_cli.register(parser.add_subparsers(dest="command", required=True))
    assert bench_cli.run(parser.parse_args(["bench", "--list"])) == 0
    listed = capsys.readouterr().out
    assert "soak\tbuild/soak.json\tbench/soak.py --minutes 10" in listed
    assert listed.count("bench/latency.py") == 1  # two sections, one command
    out = tmp_path / "B.md"
    assert bench_cli.run(parser.parse_args(["bench", "--run", "nonsense", "--out", str(out)])) == 2
    assert "unknown bench(es) ['nonsense']" in capsys.readouterr().out and not out.exists()
    assert [b.title for b in named(["latency"])] == [b.title for b in BENCHES if b.json == "build/latency.json"]
