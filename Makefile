# Two commands do all the set-up on a fresh machine (see README.md):
#   make run    installs into .venv and runs the main job (headless validation, paper defaults)
#   make test   installs into .venv (with test extras) and runs the test suite
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: run test plan reproduce install clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(PY) -m validate

plan: $(STAMP)
	$(PY) -m leglab plan

reproduce: $(STAMP)
	$(PY) -m leglab reproduce

test: $(STAMP)
	$(PY) -m pytest

clean:
	rm -rf $(VENV) artifacts/*
