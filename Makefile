# dynmodels: `make demo` and `make test` are the two commands; both create .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint docs install-check clean bench

# The editable install compiles the C plugin library (dynmodels/plugins) against the pinned mujoco;
# it is redone when the build files or the C sources change.
PLUGIN_SOURCES := $(wildcard dynmodels/plugins/*.c dynmodels/plugins/*.h dynmodels/plugins/CMakeLists.txt)

$(STAMP): pyproject.toml requirements.lock $(PLUGIN_SOURCES)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q -r requirements.lock
	$(BIN)/python -m pip install -q --no-deps -e .
	$(BIN)/python -m compileall -q dynmodels  # bytecode, as a wheel install has (none is written under PYTHONDONTWRITEBYTECODE)
	touch $@

demo: $(STAMP)
	$(BIN)/dynmodels tour

test: lint
	$(BIN)/python -m pytest

# ruff, configured in pyproject.toml: zero findings, or make test stops here.
lint: $(STAMP)
	$(BIN)/ruff check .

# docs/errors.md: the table of bad inputs and their messages, regenerated from tests/test_reliability.py;
# docs/plants.md: every plant's parameters, presets, cameras and tasks, from the registry (dynmodels.docs).
docs: $(STAMP)
	DYNMODELS_WRITE_DOCS=1 $(BIN)/python -m pytest -q tests/test_reliability.py -k docs_table
	$(BIN)/python -m dynmodels.docs docs/plants.md

# benchmarks/run.py: simulate against a C mj_step loop, mujoco.rollout and a bare Python loop; import time;
# the bindings' mjcb_time; the batched reference, sweep and render parts. Prints a table and writes
# benchmarks/results.json (benchmarks/README.md). About 17 min on the 2-core VM.
bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

# A plain, non-editable `pip install .` into a fresh venv, resolving the dependencies from pyproject.toml,
# then the installed command run from outside the source tree.
install-check:
	rm -rf build/install-check
	$(PYTHON) -m venv build/install-check
	build/install-check/bin/python -m pip install -q .
	cd build && install-check/bin/dynmodels list && install-check/bin/dynmodels check pendulum stepper

clean:
	rm -rf $(VENV) build *.egg-info
