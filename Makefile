# Two commands do all the set-up on a fresh machine (see README.md):
#   make run    installs the main job's dependencies into .venv and runs it (headless validation, paper defaults)
#   make test   installs the test extras too and runs the test suite
# pip prints each package it fetches and installs (a first install downloads ~700 MB and takes minutes).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test
PIP := $(PY) -m pip install --progress-bar on

.PHONY: run test plan reproduce install install-test clean

$(PY):
	@echo "make: creating the virtual environment $(VENV) with $(PYTHON)"
	$(PYTHON) -m venv $(VENV)
	@echo "make: upgrading pip in $(VENV)"
	$(PIP) --quiet --upgrade pip

$(STAMP): pyproject.toml | $(PY)
	@echo "make: installing leglab and the main job's pinned dependencies (numpy, scipy, matplotlib, mujoco, rerun-sdk, tqdm, drake)"
	$(PIP) -e .
	@touch $(STAMP)
	@echo "make: installed (the test extras come with 'make test')"

$(TEST_STAMP): $(STAMP)
	@echo "make: installing the test extras (pytest, sympy, pin, dask, distributed)"
	$(PIP) -e '.[test]'
	@touch $(TEST_STAMP)

install: $(STAMP)

install-test: $(TEST_STAMP)

run: $(STAMP)
	$(PY) -m validate

plan: $(STAMP)
	$(PY) -m leglab plan

reproduce: $(STAMP)
	$(PY) -m leglab reproduce

test: $(TEST_STAMP)
	@echo "make: running the test suite (a few minutes on 2 cores; the viewer tests need the system packages .ci/run installs)"
	$(PY) -m pytest

clean:
	rm -rf $(VENV) artifacts/*
