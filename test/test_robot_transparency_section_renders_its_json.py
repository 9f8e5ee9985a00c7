"""bench/robot_transparency.py's section renders its JSON: every number from the file and the verdict per row
as the bench computed it, under the source line naming the command that wrote it; the bound is the issue's
(10 % or 0.005 m)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from registered_section import render_registered

BENCH = Path(__file__).resolve().parents[1] / "bench" / "robot_transparency.py"


def _bench():
    spec = importlib.util.spec_from_file_location("robot_transparency_bench", BENCH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _row(course: str, alone: float, on_arrival: float, per_tick: float) -> dict:
    bench = _bench()

    def through(value: float) -> dict:
        return {"mean_abs_cte": value, "departures": 0,
                "transparent": abs(value - alone) <= bench.allowed(alone)}

    return {"course": course, "follower": "careful", "alone": {"mean_abs_cte": alone, "departures": 0},
            "on_arrival": through(on_arrival), "per_tick": through(per_tick)}


def test_the_section_shows_the_files_numbers_and_verdicts(tmp_path: Path) -> None:
    bench = _bench()
    data = {"command": "bench/robot_transparency.py --json x.json", "warmup": 30.0, "window": 100.0,
            "real_time_factor": 5.0, "forwarding": ["on_arrival", "per_tick"],
            "rows": [_row("chicane", 0.0700, 0.0760, 0.1000), _row("rounded_rectangle", 0.0002, 0.0051, 0.0056)]}
    text = render_registered("build/robot_transparency.json", data, tmp_path)
    assert "written by `bench/robot_transparency.py --json x.json`" in text
    assert "[30.0, 130.0) sim s after the robot starts" in text
    # 0.076 is within 10 % of 0.070 (0.007); 0.0051 within 0.005 m of 0.0002, 0.0056 is not
    assert "| chicane | careful | 0.0700 | 0 | 0.0760 | 0 | yes | 0.1000 | 0 | no |" in text
    assert "| rounded_rectangle | careful | 0.0002 | 0 | 0.0051 | 0 | yes | 0.0056 | 0 | no |" in text
    assert "on_arrival: transparent for 2 of 2" in text and "per_tick: transparent for 0 of 2" in text
    assert abs(bench.allowed(0.07) - 0.007) < 1e-12 and bench.allowed(0.0002) == 0.005
