"""State -> command latency (p50/p99/max), loop rate and mixer CPU per tick: relays vs the mixer at M = 1..16,
and the override path (a twist_mux input winning over the mixture).

    .venv/bin/python bench/latency.py --rate 500 --seconds 20 --json build/latency.json

The same as `improper-ros bench latency`; see improper_ros/experiments/demos/latency_bench.py for the method.
"""

from __future__ import annotations

import sys
from pathlib import Path

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.experiments.benchmarks.results_file import script_main  # noqa: E402
from improper_ros.experiments.demos.latency_bench import add_arguments, main_from_args  # noqa: E402

if __name__ == "__main__":
    sys.exit(script_main(__doc__, add_arguments, main_from_args))
