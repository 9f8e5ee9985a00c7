# Two commands do everything on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python
STEPS ?= 20000
STAMP := $(VENV)/.installed
SOURCES := $(shell find improper_ros config launch urdf resource scripts -type f -not -name '*.pyc' 2>/dev/null) setup.py package.xml requirements.txt

.PHONY: setup demo demo-cartpole demo-robot test lint bench soak paper clean

$(STAMP): $(SOURCES)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps --force-reinstall --no-build-isolation .
	touch $@

setup: $(STAMP)

demo: setup
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(VENV)/bin/improper-ros demo queue --steps $(STEPS)

demo-cartpole: setup
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(VENV)/bin/improper-ros demo cartpole

# the robot on the chicane: 120 sim s through ROS at 5x real time, then the five-policy table
demo-robot: setup
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(VENV)/bin/improper-ros demo robot --sim-seconds 120

test: setup
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(PY) -m pytest -q test

lint: setup
	$(VENV)/bin/ruff check improper_ros test bench examples

bench: setup
	mkdir -p build
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(PY) bench/latency.py --rate 500 --seconds 20 --json build/latency.json
	$(PY) bench/acil_ablation.py --seeds 10 --json build/ablation.json
	$(PY) bench/dwell_convergence.py --seeds 30 --ticks 50000 --json build/dwell.json
	$(PY) bench/contextual.py --seeds 10 --steps 100000 --json build/contextual.json
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(PY) bench/demo_throughput.py --slots 10000 --rounds 2 --json build/demo_throughput.json
	$(PY) bench/parallel_trials.py --json build/parallel_trials.json
	$(PY) bench/robot_mixture.py --seeds 5 --ticks 4000 --json build/robot.json
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(VENV)/bin/improper-ros bench --out BENCHMARKS.md --paper-dir build/paper $(if $(REUSE),--reuse,)

# 10 minutes of lock-step at half the flat-out rate measured first in the same run; `make bench`
# afterwards puts build/soak.json into BENCHMARKS.md
soak: setup
	mkdir -p build
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(PY) bench/soak.py --minutes 10 --rate-fraction 0.5 --json build/soak.json

paper: setup
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(VENV)/bin/improper-ros experiment paper --out build/paper --quick

clean:
	rm -rf build *.egg-info
