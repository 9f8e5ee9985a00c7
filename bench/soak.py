"""Soak: the mixer (M=2) in lock-step for N minutes, at a rate this machine can hold; RSS growth and missed ticks.

    .venv/bin/python bench/soak.py [--minutes 10] [--rate-fraction 0.5 | --rate HZ] [--json OUT]

The rate is derived in the same run: the graph first runs flat out (the next state sent as soon as
the command arrives) for FLAT_OUT_SECONDS, and the soak paces states at --rate-fraction of that
rate (a fixed 1 kHz missed 46 % of its ticks on a machine whose flat-out loop ran at 1,053 Hz,
which measures the machine, not the mixer). --rate fixes the rate instead.

A tick is missed when its command has not arrived within one period (1 ms);
slots that pass while a late answer is awaited are not sent, so they are
missed too: missed = (slots in the run - states answered in time) / slots.
RSS is the mixer process's VmRSS, sampled every few seconds; growth is the
last sample minus the first one taken after a 10 s warm-up (imports, DDS
buffers and the learner's first batches are not a leak). Targets: growth
< 10 MB, missed < 0.1 %.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tqdm import tqdm  # noqa: E402

from improper_ros.experiments.demos.bench_targets import SOAK_MISSED_FRACTION, SOAK_RSS_GROWTH_MB  # noqa: E402
from improper_ros.experiments.demos.latency_bench import DOMAIN_BASE, flat_out, paced, running  # noqa: E402

SOAK_DOMAIN = DOMAIN_BASE + 10
WARM_UP_SECONDS = 10.0
FLAT_OUT_SECONDS = 10.0
CHUNK_SECONDS = 5.0  # RSS sampling period; also the progress-bar step


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no VmRSS for pid {pid}")


def soak(minutes: float, rate_fraction: float, log_dir: Path, rate: float | None = None) -> dict[str, float]:
    """rate None: rate_fraction x the flat-out rate measured first on the same graph."""
    with running("mixer", 2, SOAK_DOMAIN, log_dir) as (graph, driver):
        flat_out_hz = flat_out(driver, FLAT_OUT_SECONDS)
        if rate is None:
            rate = rate_fraction * flat_out_hz
        paced(driver, rate, WARM_UP_SECONDS)
        pid = graph.target.process.pid
        samples = [rss_mb(pid)]
        slots = missed = 0
        chunks = max(1, round(minutes * 60.0 / CHUNK_SECONDS))
        for _ in tqdm(range(chunks), desc="soak", unit="chunk"):
            _, late, sent = paced(driver, rate, CHUNK_SECONDS)
            chunk_slots = int(rate * CHUNK_SECONDS)
            slots += chunk_slots
            missed += chunk_slots - (sent - late)
            samples.append(rss_mb(pid))
            if not graph.target.alive():
                raise RuntimeError("the mixer died during the soak")
    return {
        "minutes": chunks * CHUNK_SECONDS / 60.0,
        "flat_out_hz": flat_out_hz,
        "rate_hz": rate,
        "rate_fraction": rate / flat_out_hz,
        "slots": slots,
        "missed": missed,
        "missed_fraction": missed / slots,
        "rss_start_mb": samples[0],
        "rss_end_mb": samples[-1],
        "rss_max_mb": max(samples),
        "rss_growth_mb": samples[-1] - samples[0],
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--rate-fraction", type=float, default=0.5,
                        help="states per second as a fraction of the flat-out rate measured first (default 0.5)")
    parser.add_argument("--rate", type=float, default=None, help="a fixed rate in states per second instead")
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--logs", type=Path, default=None, help="node logs (default: a temporary directory)")
    args = parser.parse_args()
    log_dir = args.logs or Path(tempfile.mkdtemp(prefix="improper_ros_soak_"))
    log_dir.mkdir(parents=True, exist_ok=True)
    if not 0.0 < args.rate_fraction <= 1.0 or (args.rate is not None and not args.rate > 0.0):
        parser.error("--rate-fraction must be in (0, 1] and --rate positive")
    started, load_before = time.monotonic(), os.getloadavg()[0]
    result = soak(args.minutes, args.rate_fraction, log_dir, args.rate)
    result["load_average"] = [load_before, os.getloadavg()[0]]  # 1-minute load at the start and the end
    result["command"] = " ".join(["bench/soak.py", *sys.argv[1:]])
    growth_ok = result["rss_growth_mb"] < SOAK_RSS_GROWTH_MB
    missed_ok = result["missed_fraction"] < SOAK_MISSED_FRACTION
    print(
        f"{result['slots']} ticks at {result['rate_hz']:.0f} Hz ({result['rate_fraction']:.2f}x the flat-out "
        f"{result['flat_out_hz']:.0f} Hz measured first) over {result['minutes']:.1f} min "
        f"({time.monotonic() - started:.0f} s with start-up)"
    )
    print(
        f"missed ticks: {result['missed']} = {100 * result['missed_fraction']:.3f} % "
        f"({'met' if missed_ok else 'NOT met'}: < {100 * SOAK_MISSED_FRACTION:.1f} %)"
    )
    print(
        f"mixer RSS: {result['rss_start_mb']:.1f} -> {result['rss_end_mb']:.1f} MB (max {result['rss_max_mb']:.1f}), "
        f"growth {result['rss_growth_mb']:+.2f} MB ({'met' if growth_ok else 'NOT met'}: < {SOAK_RSS_GROWTH_MB:.0f} MB)"
    )
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1))
        print(f"wrote {args.json}")
    return 0 if growth_ok and missed_ok else 1


if __name__ == "__main__":
    sys.exit(main())
