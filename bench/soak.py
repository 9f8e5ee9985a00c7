"""Soak: the mixer (M=2) in lock-step at 1 kHz for N minutes; RSS growth and missed ticks.

    .venv/bin/python bench/soak.py [--minutes 10] [--rate 1000] [--json OUT]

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
import sys
import tempfile
import time
from pathlib import Path

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tqdm import tqdm  # noqa: E402

from improper_ros.experiments.demos.bench_targets import SOAK_MISSED_FRACTION, SOAK_RSS_GROWTH_MB  # noqa: E402
from improper_ros.experiments.demos.latency_bench import DOMAIN_BASE, paced, running  # noqa: E402

SOAK_DOMAIN = DOMAIN_BASE + 10
WARM_UP_SECONDS = 10.0
CHUNK_SECONDS = 5.0  # RSS sampling period; also the progress-bar step


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no VmRSS for pid {pid}")


def soak(minutes: float, rate: float, log_dir: Path) -> dict[str, float]:
    with running("mixer", 2, SOAK_DOMAIN, log_dir) as (graph, driver):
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
        "rate_hz": rate,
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
    parser.add_argument("--rate", type=float, default=1000.0, help="states per second")
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--logs", type=Path, default=None, help="node logs (default: a temporary directory)")
    args = parser.parse_args()
    log_dir = args.logs or Path(tempfile.mkdtemp(prefix="improper_ros_soak_"))
    log_dir.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    result = soak(args.minutes, args.rate, log_dir)
    growth_ok = result["rss_growth_mb"] < SOAK_RSS_GROWTH_MB
    missed_ok = result["missed_fraction"] < SOAK_MISSED_FRACTION
    print(
        f"{result['slots']} ticks at {args.rate:.0f} Hz over {result['minutes']:.1f} min "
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
