# Quickstart: `make demo` (the paper's pressure tables and figures) and `make test` (the test suite);
# `make docs` builds the documentation site into out/docs (open out/docs/index.html).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_OUT := out/demo
DOCS_OUT := out/docs

.PHONY: demo test test-slow test-peer docs wheel-check install clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,distributed,docs]'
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

# The peer runs against CalculiX on the 14 mm ankle knit (cylinder and ellipse, about 20 minutes each; not in CI).
test-peer: $(STAMP)
	$(BIN)/python -m pytest -m peer

# The documentation site, warnings as errors; the gallery runs the fast examples (docs/_ext/compfem_docs.py).
docs: $(STAMP)
	COMPFEM_THREADS=$${COMPFEM_THREADS:-1} $(BIN)/sphinx-build -W --keep-going -b html docs $(DOCS_OUT)
	@echo "documentation: $(DOCS_OUT)/index.html"

# Build the wheel, install only it in a fresh venv, and reproduce the paper's tables from there.
wheel-check: $(STAMP)
	$(BIN)/python tools/wheel_check.py

clean:
	rm -rf $(VENV) build dist out src/*.egg-info docs/_generated docs/auto_examples docs/sg_execution_times.rst
