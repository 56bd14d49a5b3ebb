# alter-sim: every target installs what it needs by itself.
SHELL := /bin/bash
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
APT_PACKAGES := libosmesa6 libegl1 libegl-mesa0 libgl1-mesa-dri libusb-1.0-0
# two pytest workers, one test module at a time each: one process alone keeps ~1.2 of 2 cores busy; the 25
# slowest tests listed at the end
PYTEST_WORKERS ?= -n 2 --dist loadscope --durations=25
export MUJOCO_GL ?= osmesa
export PYOPENGL_PLATFORM ?= osmesa

.PHONY: setup system-deps demo test test-avx2 test-all fuzz bench lint clean update-baseline

setup: $(STAMP)

system-deps:
	@missing=""; for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && apt-get install -y -qq $$missing; \
	  else sudo apt-get update -qq && sudo apt-get install -y -qq $$missing; fi; \
	fi

$(STAMP): pyproject.toml
	@$(MAKE) --no-print-directory system-deps
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q torch==2.13.0
	$(BIN)/python -m pip install -q -e '.[dev]'
	touch $(STAMP)

demo: setup
	$(BIN)/alter-sim run demo --out out/demo --overwrite
	@echo "demo: the report is out/demo/report.md (plots and sample frames beside it)"

test: setup
	$(BIN)/ruff check .
	$(BIN)/lint-imports --no-cache
	$(BIN)/python -m pytest -q $(PYTEST_WORKERS)

test-avx2: setup
	$(BIN)/python -m scenarios.cpu_kind avx2 $(BIN)/python -m pytest -q $(PYTEST_WORKERS)

fuzz: setup
	HYPOTHESIS_PROFILE=explore $(BIN)/python -m pytest -q $(PYTEST_WORKERS) tests/test_input_fuzz.py \
		tests/test_scenario_fuzz.py tests/test_env_inputs.py tests/test_log_reader.py

test-all: setup
	$(BIN)/python -m pytest -q $(PYTEST_WORKERS) -m "slow or not slow"

update-baseline: setup
	$(BIN)/alter-sim gate --update --quiet --overwrite

bench: setup
	$(BIN)/alter-sim bench sim --json out/bench/sim.json --overwrite

lint: setup
	$(BIN)/ruff check .
	$(BIN)/lint-imports --no-cache

clean:
	rm -rf $(VENV) out .pytest_cache .ruff_cache
