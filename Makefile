# dynmodels: `make install` sets up .venv with the runtime and dynmodels only; `make demo`, `make test`,
# `make docs` and `make bench` install what they need on top.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEV_STAMP := $(VENV)/.dev-installed

.PHONY: install demo test lint generated docs install-check clean bench

# The editable install compiles the C plugin library (dynmodels/plugins) against the pinned mujoco;
# it is redone when the build files or the C sources change.
PLUGIN_SOURCES := $(wildcard dynmodels/plugins/*.c dynmodels/plugins/*.h dynmodels/plugins/CMakeLists.txt)

install: $(STAMP)

# requirements.lock: the runtime's exact set (pip freeze of `pip install .`'s dependencies).
$(STAMP): pyproject.toml requirements.lock $(PLUGIN_SOURCES)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q -r requirements.lock
	$(BIN)/python -m pip install -q --no-deps -e .
	$(BIN)/python -m compileall -q dynmodels  # bytecode, as a wheel install has (none is written under PYTHONDONTWRITEBYTECODE)
	touch $@

# requirements-dev.lock: the runtime's set plus the test, docs and ray extras (the same runtime versions).
$(DEV_STAMP): $(STAMP) requirements-dev.lock
	$(BIN)/python -m pip install -q -r requirements-dev.lock
	touch $@

demo: $(STAMP)
	$(BIN)/dynmodels tour

# The registry's generated pages are renewed first, so that a new plant (its module and MJCF file) passes
# with nothing else edited; commit what they change.
# Two workers (pytest-xdist), a test file whole on one and the docs site's tests together (tests/conftest.py's
# scheduler): the suite's minutes nearly halved on the 2-core machine.
test: lint generated
	$(BIN)/python -m pytest -n 2

# ruff, configured in pyproject.toml: zero findings, or make test stops here.
lint: $(DEV_STAMP)
	$(BIN)/ruff check .

# What the registry generates (dynmodels.docs): docs/plants.md, every plant's parameters, presets, cameras
# and tasks, and docs/conventions.md's table of every state's and input's unit, zero and sign.
generated: $(STAMP)
	$(BIN)/python -m dynmodels.docs docs/plants.md
	$(BIN)/python -m dynmodels.docs --conventions docs/conventions.md

# docs/errors.md: the table of bad inputs and their messages, regenerated from tests/test_reliability.py;
# the registry's pages (generated); then the site (mkdocs.yml) into build/site, every warning an error, the
# tutorials executed. The two variables silence a plugin's banner about MkDocs 2, which starts with
# "WARNING" and is no build warning.
docs: $(DEV_STAMP) generated
	DYNMODELS_WRITE_DOCS=1 $(BIN)/python -m pytest -q tests/test_reliability.py -k docs_table
	NO_MKDOCS_2_WARNING=1 DISABLE_MKDOCS_2_WARNING=true $(BIN)/python -m mkdocs build --strict

# benchmarks/run.py: simulate against a C mj_step loop, mujoco.rollout and a bare Python loop; import time;
# the bindings' mjcb_time; the batched reference, sweep and render parts. Prints a table and writes
# benchmarks/results.json (benchmarks/README.md). About 17 min on the 2-core VM.
bench: $(DEV_STAMP)
	$(BIN)/python benchmarks/run.py

# The wheel `python -m build` makes, installed into a fresh venv with its dependencies resolved from
# pyproject.toml (no lock, no extras), then the installed command run from outside the source tree;
# the last line is the runtime install's size.
install-check: $(DEV_STAMP)
	rm -rf build/install-check build/dist
	$(BIN)/python -m build -q --wheel -o build/dist . >/dev/null
	$(PYTHON) -m venv build/install-check
	build/install-check/bin/python -m pip install -q build/dist/dynmodels-*.whl
	cd build && install-check/bin/dynmodels --version && install-check/bin/dynmodels list \
	  && install-check/bin/dynmodels check pendulum stepper
	build/install-check/bin/python -c "import importlib.util as u, sys; extra = [m for m in ('ray', 'playwright', \
	  'hypothesis', 'ruff', 'pytest', 'mkdocs', 'jax', 'mujoco.mjx') if u.find_spec(m)]; \
	  sys.exit(f'the runtime pulled {extra}' if extra else 0)"
	# every Python module imports without the extras (those import Ray and JAX where they are used)
	cd build && install-check/bin/python -c "import importlib, importlib.util as u, pkgutil, dynmodels; \
	  [importlib.import_module(m.name) for m in pkgutil.walk_packages(dynmodels.__path__, 'dynmodels.') \
	  if m.name != 'dynmodels.__main__' and u.find_spec(m.name).origin.endswith('.py')]"
	du -sh build/install-check

clean:
	rm -rf $(VENV) build *.egg-info
