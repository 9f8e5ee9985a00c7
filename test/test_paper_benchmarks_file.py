"""BENCHMARKS.md gathers the paper table, ticks/s and the machine; missing parts say 'not measured'."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from improper_ros.experiments.cli import bench as bench_cli
from improper_ros.experiments.cli import paper as paper_cli
from improper_ros.experiments.paper.benchmarks import write_benchmarks


def test_benchmarks_file_from_a_tiny_paper_run(tmp_path: Path) -> None:
    assert paper_cli.main(["--out", str(tmp_path / "paper"), "--tiny", "--quiet", "--no-tables",
                           "--cases", "nac_equal_rates"]) == 0
    out = tmp_path / "BENCHMARKS.md"
    text = write_benchmarks(out, tmp_path / "paper" / "summary.json", None, tmp_path / "missing.py")
    assert out.read_text() == text
    assert "nac_equal_rates" in text
    assert "nproc" in text and "Python" in text
    assert text.count("not measured") >= 3  # latency, ticks/s (script missing), lock-step rate


def test_bench_subcommand_parses() -> None:
    parser = argparse.ArgumentParser(prog="improper-ros")
    bench_cli.register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["bench", "--out", "x.md", "--reuse"])
    assert args.func is bench_cli.run and args.reuse


def test_latency_json_of_bench_latency_becomes_tables(tmp_path: Path) -> None:
    row = {"p50_us": 700.0, "p99_us": 1100.0, "max_us": 2700.0, "max_loop_hz": 1486.6, "states": 10, "missed": 0}
    latency = {"relay": row, "mixer_m2": row, "ratios": {"mixer_m2/relay": {k: 1.0 for k in
                                                                          ("p50_us", "p99_us", "max_us",
                                                                           "max_loop_hz")}},
               "settings": {"rate_hz": 500.0}}
    path = tmp_path / "latency.json"
    path.write_text(json.dumps(latency))
    text = write_benchmarks(tmp_path / "B.md", None, path, tmp_path / "missing.py")
    assert "| mixer_m2/relay | 1.00 | 1.00 | 1.00 | 1.00 |" in text
    assert "relay: 1487 Hz" in text and str(path) in text


def test_soak_json_becomes_a_table_with_verdicts(tmp_path: Path) -> None:
    soak = {"minutes": 10.0, "rate_hz": 1000.0, "slots": 600000, "missed": 1200, "missed_fraction": 0.002,
            "rss_start_mb": 74.0, "rss_end_mb": 74.5, "rss_max_mb": 74.6, "rss_growth_mb": 0.5}
    path = tmp_path / "soak.json"
    path.write_text(json.dumps(soak))
    text = write_benchmarks(tmp_path / "B.md", None, None, tmp_path / "missing.py", path)
    assert "| missed ticks | 1200 (0.200 %) | < 0.1 % (NOT met) |" in text
    assert "| mixer RSS growth | +0.50 MB (74.0 -> 74.5 MB) | < 10 MB (met) |" in text
    assert "Soak" in write_benchmarks(tmp_path / "C.md", None, None, tmp_path / "missing.py")  # section kept
    assert "flat-out" not in text  # no latency JSON: no headroom line
    latency = tmp_path / "latency.json"
    latency.write_text(json.dumps({"mixer_m2": {"p50_us": 900.0, "p99_us": 2000.0, "max_us": 9000.0,
                                                "max_loop_hz": 1250.0, "states": 10, "missed": 0}}))
    text = write_benchmarks(tmp_path / "D.md", None, latency, tmp_path / "missing.py", path)
    assert "The soak's 1000 Hz is 0.80x the flat-out mixer_m2 loop rate in the latency section (1250 Hz" in text


def test_a_soak_at_a_rate_of_its_own_run_says_so_and_not_the_latency_headroom(tmp_path: Path) -> None:
    soak = {"minutes": 1.0, "flat_out_hz": 606.0, "rate_hz": 303.0, "rate_fraction": 0.5, "slots": 18180,
            "missed": 10, "missed_fraction": 10 / 18180, "rss_start_mb": 83.5, "rss_end_mb": 83.5, "rss_max_mb": 83.5,
            "rss_growth_mb": 0.02, "command": "bench/soak.py --minutes 1", "load_average": [11.9, 12.5]}
    path = tmp_path / "soak.json"
    path.write_text(json.dumps(soak))
    latency = tmp_path / "latency.json"
    latency.write_text(json.dumps({"mixer_m2": {"p50_us": 900.0, "p99_us": 2000.0, "max_us": 9000.0,
                                                "max_loop_hz": 1250.0, "states": 10, "missed": 0}}))
    text = write_benchmarks(tmp_path / "B.md", None, latency, tmp_path / "missing.py", path)
    assert "Mixer with M=2 in lock-step at 303 Hz for 1.0 min (18180 slots" in text
    assert "The rate is 0.50x the flat-out loop rate measured first in the same run (606 Hz" in text
    assert "command: `bench/soak.py --minutes 1`" in text and "load average was 11.9 at the start and 12.5" in text
    assert "| missed ticks | 10 (0.055 %) | < 0.1 % (met) |" in text
    assert "in the latency section" not in text.split("## Soak")[1].split("##")[0]


def test_per_m_table_and_targets_of_the_latency_json(tmp_path: Path) -> None:
    row = {"p50_us": 400.0, "p99_us": 800.0, "max_us": 2000.0, "max_loop_hz": 3000.0, "states": 10, "missed": 0,
           "cpu_us_per_tick": 120.0}
    latency = {"relay_m2": row, "mixer_m2": {**row, "p50_us": 480.0, "cpu_us_per_tick": 150.0},
               "per_m": [{"M": 2, "cpu_us_per_tick": 150.0, "p50_us": 480.0, "p99_us": 800.0, "max_loop_hz": 3000.0,
                          "relay": "relay_m2", "p50_us_ratio": 1.2, "p99_us_ratio": 1.0, "max_loop_hz_ratio": 1.0},
                         {"M": 4, "cpu_us_per_tick": 190.0, "p50_us": 600.0, "p99_us": 900.0, "max_loop_hz": 2000.0}],
               "targets": {"mixer_m2/relay_m2": {"p50_us": {"ratio": 1.2, "limit": 1.1, "met": False},
                                                 "max_loop_hz": {"ratio": 1.0, "limit": 0.9, "met": True}}}}
    path = tmp_path / "latency.json"
    path.write_text(json.dumps(latency))
    text = write_benchmarks(tmp_path / "B.md", None, path, tmp_path / "missing.py")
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
    path = tmp_path / "throughput.json"
    path.write_text(json.dumps(throughput))
    text = write_benchmarks(tmp_path / "B.md", None, None, tmp_path / "missing.py", throughput_json=path)
    assert "| slots/s | 500 | 800 |" in text
    assert "| CPU us/slot: mixer | 700 | 650 |" in text and "| CPU us/slot: all five | 900 | 850 |" in text
    assert "after/before: 1.60x slots/s (target >= 3x: NOT met)." in text


def test_ablation_json_becomes_the_ablation_table(tmp_path: Path) -> None:
    from improper_ros.experiments.paper.ablation import run_ablation

    summary = run_ablation(seeds=1, paper_budget=2_000, rows=["robust (all add-ons)", "paper, phi = s / buffer"],
                           processes=1, progress=False)
    summary["command"] = "bench/acil_ablation.py --seeds 1"
    path = tmp_path / "ablation.json"
    path.write_text(json.dumps(summary))
    text = write_benchmarks(tmp_path / "B.md", None, None, tmp_path / "missing.py", ablation_json=path)
    assert "From `" in text and "written by `bench/acil_ablation.py --seeds 1`" in text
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
             "settings": {"seeds": 3, "ticks": 50_000}}
    path = tmp_path / "dwell.json"
    path.write_text(json.dumps(dwell))
    text = write_benchmarks(tmp_path / "B.md", None, None, tmp_path / "missing.py", dwell_json=path)
    assert "3 seeds of 50,000 ticks" in text
    assert "| hold_ticks: 1 | 400-600 (median 500) | 400-600 (median 500) | 93%-99% (median 97%) | 0.498 |" in text
    assert "| hold_ticks: 10 | 400-600 (median 500) | never (3 seeds) | never (3 seeds) | 0.048 |" in text
