# Quickstart: `make demo` (the paper's pressure tables and figures) and `make test` (the test suite).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_OUT := out/demo

.PHONY: demo test test-slow wheel-check install clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,distributed]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/compfem paper --out $(DEMO_OUT) --figures

# The import layers first (pyproject.toml's [tool.importlinter]), then the tests.
test: $(STAMP)
	$(BIN)/lint-imports --no-logo
	$(BIN)/python -m pytest

# The long runs marked slow (the README's explicit slide of the paper ankle, about 2 minutes).
test-slow: $(STAMP)
	$(BIN)/python -m pytest -m slow

# Build the wheel, install only it in a fresh venv, and reproduce the paper's tables from there.
wheel-check: $(STAMP)
	$(BIN)/python tools/wheel_check.py

clean:
	rm -rf $(VENV) build dist out src/*.egg-info
