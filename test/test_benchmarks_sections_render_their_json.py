"""Each section of BENCHMARKS.md renders its bench's JSON: the numbers of the file, verdicts computed from them."""

from __future__ import annotations

import json
from pathlib import Path

from improper_ros.experiments.benchmarks import document
from improper_ros.experiments.benchmarks.registry import BENCHES
from improper_ros.experiments.cli import paper as paper_cli


def _section(root: Path, json_name: str, data: dict | None = None, title: str | None = None) -> str:
    """The rendered section of the registered bench that reads build/<json_name> (data written there first)."""
    if data is not None:
        (root / "build").mkdir(exist_ok=True)
        (root / "build" / json_name).write_text(json.dumps(data))
    bench = next(b for b in BENCHES if b.json == f"build/{json_name}" and (title is None or title in b.title))
    return "\n".join(document.section(bench, root))


def test_the_paper_section_from_a_tiny_paper_run(tmp_path: Path) -> None:
    assert paper_cli.main(["--out", str(tmp_path / "build" / "paper"), "--tiny", "--quiet", "--no-tables",
                           "--cases", "nac_equal_rates", "--workers", "0"]) == 0
    text = _section(tmp_path, "paper/summary.json")
    assert "From `build/paper/summary.json`, written by `improper-ros experiment paper --quick" in text
    assert "The tiny size, " in text and "| nac_equal_rates | Fig. 3(a) | 1/1 (0.4, 0.4) |" in text
    assert "### Baselines" in text and "### Cartpole falls" not in text  # no tables in this run


def test_latency_json_of_bench_latency_becomes_tables(tmp_path: Path) -> None:
    row = {"p50_us": 700.0, "p99_us": 1100.0, "max_us": 2700.0, "max_loop_hz": 1486.6, "states": 10, "missed": 0}
    latency = {"relay": row, "mixer_m2": row, "ratios": {"mixer_m2/relay": {k: 1.0 for k in
                                                                          ("p50_us", "p99_us", "max_us",
                                                                           "max_loop_hz")}},
               "settings": {"rate_hz": 500.0}}
    text = _section(tmp_path, "latency.json", latency, "Latency")
    assert "| mixer_m2/relay | 1.00 | 1.00 | 1.00 | 1.00 |" in text
    assert "From `build/latency.json`, written by `bench/latency.py --rate 500" in text
    assert "relay: 1487 Hz" in _section(tmp_path, "latency.json", title="loop rate")


def test_a_soak_at_a_rate_of_its_own_run_says_so_and_not_the_latency_headroom(tmp_path: Path) -> None:
    soak = {"minutes": 1.0, "flat_out_hz": 606.0, "rate_hz": 303.0, "rate_fraction": 0.5, "slots": 18180,
            "missed": 10, "missed_fraction": 10 / 18180, "rss_start_mb": 83.5, "rss_end_mb": 83.5, "rss_max_mb": 83.5,
            "rss_growth_mb": 0.02, "command": "bench/soak.py --minutes 1", "load_average": [11.9, 12.5]}
    text = _section(tmp_path, "soak.json", soak)
    assert "From `build/soak.json`, written by `bench/soak.py --minutes 1`." in text
    assert "Mixer with M=2 in lock-step at 303 Hz for 1.0 min (18180 slots" in text
    assert "The rate is 0.50x the flat-out loop rate measured first in the same run (606 Hz" in text
    assert "command: `bench/soak.py --minutes 1`" in text and "load average was 11.9 at the start and 12.5" in text
    assert "| missed ticks | 10 (0.055 %) | < 0.1 % (met) |" in text
    assert "| mixer RSS growth | +0.02 MB (83.5 -> 83.5 MB) | < 10 MB (met) |" in text
    soak.update(missed=1200, missed_fraction=1200 / 18180, rss_growth_mb=12.5, rss_end_mb=96.0)
    text = _section(tmp_path, "soak.json", soak)
    assert "| missed ticks | 1200 (6.601 %) | < 0.1 % (NOT met) |" in text
    assert "| mixer RSS growth | +12.50 MB (83.5 -> 96.0 MB) | < 10 MB (NOT met) |" in text


def test_per_m_table_and_targets_of_the_latency_json(tmp_path: Path) -> None:
    row = {"p50_us": 400.0, "p99_us": 800.0, "max_us": 2000.0, "max_loop_hz": 3000.0, "states": 10, "missed": 0,
           "cpu_us_per_tick": 120.0}
    latency = {"relay_m2": row, "mixer_m2": {**row, "p50_us": 480.0, "cpu_us_per_tick": 150.0},
               "per_m": [{"M": 2, "cpu_us_per_tick": 150.0, "p50_us": 480.0, "p99_us": 800.0, "max_loop_hz": 3000.0,
                          "relay": "relay_m2", "p50_us_ratio": 1.2, "p99_us_ratio": 1.0, "max_loop_hz_ratio": 1.0},
                         {"M": 4, "cpu_us_per_tick": 190.0, "p50_us": 600.0, "p99_us": 900.0, "max_loop_hz": 2000.0}],
               "targets": {"mixer_m2/relay_m2": {"p50_us": {"ratio": 1.2, "limit": 1.1, "met": False},
                                                 "max_loop_hz": {"ratio": 1.0, "limit": 0.9, "met": True}}}}
    text = _section(tmp_path, "latency.json", latency, "Latency")
    assert "| mixer_m2 | 480 | 800 | 2000 | 3000 | 150 | 10 | 0 |" in text
    assert "| 2 | 150 | 480 | 800 | 3000 | relay_m2 | 1.20 | 1.00 | 1.00 |" in text
    assert "| 4 | 190 | 600 | 900 | 2000 | – | – | – | – |" in text
    assert "| mixer_m2/relay_m2 p50_us | 1.20x | <= 1.1x | NOT met |" in text
    assert "| mixer_m2/relay_m2 max_loop_hz | 1.00x | >= 0.9x | met |" in text


def test_demo_throughput_json_becomes_a_before_after_table(tmp_path: Path) -> None:
    def variant(rate: float, mixer: float) -> dict:
        cpu = {"recorder": 200.0, "mixer": mixer}
        return {"slots_per_second": rate, "cpu_us_per_slot": cpu, "cpu_us_per_slot_total": sum(cpu.values()),
                "machine_busy_us_per_slot": 500.0, "recorder_complete": True}

    throughput = {"before": variant(500.0, 700.0), "after": variant(800.0, 650.0), "speedup": 1.6,
                  "settings": {"slots": 10000}}
    text = _section(tmp_path, "demo_throughput.json", throughput)
    assert "| slots/s | 500 | 800 |" in text
    assert "| CPU us/slot: mixer | 700 | 650 |" in text and "| CPU us/slot: all five | 900 | 850 |" in text
    assert "after/before: 1.60x slots/s (target >= 3x: NOT met)." in text


def test_ablation_json_becomes_the_ablation_table(tmp_path: Path) -> None:
    from improper_ros.experiments.paper.ablation import run_ablation

    summary = run_ablation(seeds=1, paper_budget=2_000, rows=["robust (all add-ons)", "paper, phi = s / buffer"],
                           processes=1, progress=False)
    summary["command"] = "bench/acil_ablation.py --seeds 1"
    text = _section(tmp_path, "ablation.json", summary)
    assert "From `build/ablation.json`, written by `bench/acil_ablation.py --seeds 1`." in text
    robust = summary["rows"]["robust (all add-ons)"]["cases"]["(0.4, 0.4) from pi = 0.8"]
    steps = f"{robust['median']:.0f}" if robust["median"] is not None else f"> {robust['budget']:.3g}"
    assert f"| robust (all add-ons) | {steps} ({robust['reached']}/1) | {robust['tail_ratio']:.3f} |" in text
    assert "| paper, phi = s / buffer | > 2e+03 (0/1) |" in text and "enter_and_hold" in text


def test_dwell_json_becomes_the_dwell_table(tmp_path: Path) -> None:
    stats = {"min": 400.0, "median": 500.0, "max": 600.0, "missing": 0}
    never = {"min": None, "median": None, "max": None, "missing": 3}
    dwell = {"hold_ticks_1": {"first_entry": stats, "settled": stats, "in_band_after_entry":
                              {"min": 0.93, "median": 0.97, "max": 0.99, "missing": 0},
                              "switches_per_tick": {"min": 0.49, "median": 0.498, "max": 0.5, "missing": 0}},
             "hold_ticks_10": {"first_entry": stats, "settled": never, "in_band_after_entry": never,
                               "switches_per_tick": {"min": 0.04, "median": 0.048, "max": 0.05, "missing": 0}},
             "settings": {"seeds": 3, "ticks": 50_000}, "command": "bench/dwell_convergence.py --seeds 3"}
    text = _section(tmp_path, "dwell.json", dwell)
    assert "3 seeds of 50,000 ticks" in text
    assert "| hold_ticks: 1 | 400-600 (median 500) | 400-600 (median 500) | 93%-99% (median 97%) | 0.498 |" in text
    assert "| hold_ticks: 10 | 400-600 (median 500) | never (3 seeds) | never (3 seeds) | 0.048 |" in text


def test_ticks_json_becomes_the_ticks_table(tmp_path: Path) -> None:
    ticks = {"nac": 309994.4, "fixed": 509757.0, "command": "bench/core_ticks_per_second.py"}
    text = _section(tmp_path, "ticks.json", ticks)
    assert "| nac | 309994 |" in text and "| fixed | 509757 |" in text


def test_trials_json_becomes_the_side_by_side_table_with_its_load_balance(tmp_path: Path) -> None:
    trials = {"command": "python bench/parallel_trials.py --size tiny --json build/parallel_trials.json",
              "size": "tiny", "cases": "all", "tables": True, "cpus": 2, "wall_seconds": {"1": 40.0, "2": 21.0},
              "speedup": 40.0 / 21.0, "target_speedup": 1.8, "identical": True, "tasks": 82,
              "load_balance": {"task_seconds": 38.0, "longest_task": {"label": "spge_path4/spge/paper/seed 0",
                                                                       "seconds": 6.0},
                               "critical_path_seconds": 9.0, "workers": 2, "shortest_wall_seconds": 19.0,
                               "best_speedup": 2.0}}
    text = _section(tmp_path, "parallel_trials.json", trials, "workers (bench")
    assert "written by `python bench/parallel_trials.py --size tiny" in text
    assert "On 2 CPUs: the tiny size (82 tasks, cases: all), each run on fresh worker processes" in text
    assert "| 2 | 21 s | 1.90x |" in text and "Target: at least 1.8x with 2 workers: met." in text
    assert "38 task-seconds; the longest task 6 s (`spge_path4/spge/paper/seed 0`)" in text
    assert "9 s. So 2 workers need at least 19 s: at most 2.00x." in text
    del trials["load_balance"]  # a JSON of an older bench: no such line
    trials["speedup"] = 1.69
    text = _section(tmp_path, "parallel_trials.json", trials, "workers (bench")
    assert "Load balance" not in text and "with 2 workers: not met." in text
