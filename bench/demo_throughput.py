"""Queue demo slots/s through ROS and CPU per process per slot, a baseline commit against this tree.

    .venv/bin/python bench/demo_throughput.py --slots 10000 --rounds 2 --json build/demo_throughput.json

See improper_ros/experiments/demos/demo_throughput.py for the method; --baseline picks the git commit
of "before".
"""

from __future__ import annotations

import sys
from pathlib import Path

# run as a plain script from a checkout: make the package importable without installing it
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from improper_ros.experiments.benchmarks.results_file import script_main  # noqa: E402
from improper_ros.experiments.demos.demo_throughput import add_arguments, main_from_args  # noqa: E402

if __name__ == "__main__":
    sys.exit(script_main(__doc__, add_arguments, main_from_args))
