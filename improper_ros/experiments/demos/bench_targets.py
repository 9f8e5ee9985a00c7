"""The benchmarks' targets that more than one module checks: the bench that measures and prints, and
experiments/benchmarks/sections.py that renders its BENCHMARKS.md section (latency's are in
latency_bench.TARGETS, whose verdicts travel in its JSON)."""

THROUGHPUT_SPEEDUP = 3.0  # demo slots/s, after / before (bench/demo_throughput.py)
SOAK_MISSED_FRACTION = 0.001  # late ticks in the 10-minute soak (bench/soak.py)
SOAK_RSS_GROWTH_MB = 10.0  # the mixer's RSS growth over the soak
