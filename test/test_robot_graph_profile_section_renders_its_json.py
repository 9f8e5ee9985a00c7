"""bench/robot_graph_profile.py's section renders its JSON: medians over the rounds per process, before beside
after, the main thread's CPU in brackets, the busiest callbacks and the messages per topic, under the source
line naming the command that wrote it."""

from __future__ import annotations

from pathlib import Path

from registered_section import render_registered


def _run(cpu: float, main: float, wakeups: float, done_rate: float, sim_per_wall: float) -> dict:
    process = {"cpu_per_sim_s": cpu, "cpu_per_sim_s_by_thread": {"main": main, "dds": cpu - main, "other": 0.0},
               "cpu_per_wall_s": cpu * sim_per_wall, "wakeups_per_sim_s": wakeups, "callbacks_per_sim_s": 120.0,
               "rss_mb": 80.0, "callbacks": {"subscription /clock": 58.0, "subscription /odom": 30.0}}
    return {"window": {"sim_seconds": 35.0, "wall_seconds": 35.0 / sim_per_wall, "from_sim": 5.0},
            "sim_per_wall": sim_per_wall, "machine_cpu_per_wall_s": 1.5, "total_cpu_per_sim_s": cpu,
            "processes": {"careful": process}, "topics": {"/done": done_rate, "/odom": 60.0},
            "recording_complete": True}


def test_the_section_shows_the_medians_of_the_files_rounds(tmp_path: Path) -> None:
    data = {"command": "bench/robot_graph_profile.py --rounds 3 --json x.json", "sim_seconds": 40.0,
            "real_time_factor": 5.0, "rounds": 3, "baseline": "b201249", "warmup": 5.0, "cpus": 2,
            "load_average": [1.5, 2.5],
            "runs": {"before": [_run(0.07, 0.05, 400, 60.0, 2.0), _run(0.10, 0.06, 600, 60.0, 3.5),
                                _run(0.08, 0.07, 450, 60.0, 2.5)],
                     "after": [_run(0.04, 0.03, 200, 0.0, 4.0), _run(0.05, 0.02, 250, 0.0, 6.0),
                               _run(0.09, 0.08, 400, 0.0, 4.5)]}}
    text = render_registered("build/robot_graph_profile.json", data, tmp_path)
    assert "written by `bench/robot_graph_profile.py --rounds 3 --json x.json`" in text
    assert "before: the nodes and config of commit b201249" in text
    # the median of each column over the three rounds: their means (0.083, 0.067, 483 ...) would differ
    assert "| careful | 0.080 (0.060) | 450 | 120 | 0.050 (0.030) | 250 | 120 |" in text
    assert "| sim s per wall s | 2.50 | 4.50 |" in text
    assert "| careful | subscription /clock 58; subscription /odom 30 |" in text
    assert "| /done | 60.0 | 0.0 |" in text and "| /odom | 60.0 | 60.0 |" in text
    assert "average was 1.5 at the start and 2.5 at the end" in text
