# mmr: `make test` (everything) and `make demo`, which set everything up first if needed, and
# `make check` (lint and the fast tier, for every edit).
SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
ENV := source scripts/env.sh &&
# Every make target keeps DDS on this host and in a domain of its own (see docs/network.md).
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export ROS_DOMAIN_ID ?= $(shell echo $$(( ($$$$ % 90) + 101 )))

.PHONY: setup build check test lint format clean demo bench

setup:  ## create .venv, fix the wheels' CMake paths, colcon build (idempotent)
	bash scripts/setup.sh

build: setup

lint: setup  ## ruff: lint and format check
	$(ENV) ruff check . && ruff format --check .

format: setup
	$(ENV) ruff format . && ruff check --fix .

check: setup lint  ## lint, then the tests without the system marker (no process, no DDS), 2 at once
	$(ENV) bash scripts/check.sh

test: setup lint  ## setup if needed, build, lint, the whole test suite in two workers (conftest.py)
	$(ENV) python -m pytest -n 2 --durations=25

demo: setup  ## the Ch. 4 simulation: two robots, 30 % mismatch, VDC; metrics table and outputs
	$(ENV) mmr run ch4_sim --report --out runs/demo-$$(date +%Y%m%d-%H%M%S)

bench: setup  ## every benchmark, one after the other; writes docs/benchmarks.md (about 4 minutes)
	$(ENV) python bench/run_all.py

clean:  ## remove build outputs (keeps .venv)
	rm -rf ros2_ws/build ros2_ws/install ros2_ws/log
	find ros2_ws/src -name '*.so' -delete
