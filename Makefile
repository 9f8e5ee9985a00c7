# Two commands do everything on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python
STEPS ?= 20000
STAMP := $(VENV)/.installed
SOURCES := $(shell find improper_ros config launch urdf resource scripts -type f -not -name '*.pyc' 2>/dev/null) setup.py package.xml requirements.txt

.PHONY: setup setup-bench demo demo-cartpole demo-robot test lint docs params bench soak paper clean

$(STAMP): $(SOURCES)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps --force-reinstall --no-build-isolation .
	touch $@

setup: $(STAMP)

# the bench extra (PPO): torch's CPU wheel first (pip takes 2.13.0 from this machine's disk), so that
# stable-baselines3 finds torch installed and does not pull a CUDA build
setup-bench: setup
	$(PY) -c "import torch" 2>/dev/null || $(PY) -m pip install --quiet torch==2.13.0
	$(PY) -c "import stable_baselines3" 2>/dev/null || $(PY) -m pip install --quiet stable-baselines3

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

# the documentation (doc/, as rosdoc2 lays it out) into build/docs; any Sphinx warning fails it
docs: setup
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(PY) -m sphinx -W --keep-going -q -b html doc build/docs
	@echo "open build/docs/index.html"

# after a node's parameters change: what --help prints and doc/reference/parameters.md, read from the nodes
params: setup
	AMENT_PREFIX_PATH=$(abspath $(VENV)) ROS_DOMAIN_ID=$${ROS_DOMAIN_ID:-99} $(PY) -m improper_ros.nodes.declared_parameters --write

# every bench of improper_ros/experiments/benchmarks/registry.py, then BENCHMARKS.md whole from their JSON;
# REUSE=1 runs only the benches whose JSON is missing
bench: setup-bench
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(VENV)/bin/improper-ros bench --run $(if $(REUSE),--missing,) --out BENCHMARKS.md

# 10 minutes of lock-step at half the flat-out rate measured first in the same run, then BENCHMARKS.md again
soak: setup
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(VENV)/bin/improper-ros bench --run soak --out BENCHMARKS.md

paper: setup
	AMENT_PREFIX_PATH=$(abspath $(VENV)) $(VENV)/bin/improper-ros experiment paper --out build/paper --quick

clean:
	rm -rf build *.egg-info
