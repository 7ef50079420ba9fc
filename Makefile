# Two commands on a fresh machine: `make run` and `make test`. Both create .venv and install the
# project with the exact versions of constraints.txt first.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install run test test-fast lint docs fmus bench mutants dist clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e ".[test,docs]"
	touch $(STAMP)

install: $(STAMP)

fmus: install
	$(PY) build_fmus.py

run: install
	$(VENV)/bin/gearcosim run scenarios/quickstart.toml --out results/quickstart --overwrite

test: install
	$(PY) -m pytest

# The developer's inner loop: no test marked slow (over ~5 s) or fmu (builds or loads an FMU).
test-fast: install
	$(PY) -m pytest -q -m "not slow and not fmu"

# mypy ([tool.mypy] in pyproject.toml) finds the packages through the links in build/mypy: it reads no
# import hook, so not the editable install's mapping of gearcosim to orchestrator/.
lint: install
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	mkdir -p build/mypy
	ln -sfn ../../orchestrator build/mypy/gearcosim
	ln -sfn ../../fmus/ersfd_damper/ersfd build/mypy/ersfd
	ln -sfn ../../fmus/gear_8dof/gearpair build/mypy/gearpair
	$(VENV)/bin/mypy

# The HTML site of docs/ into build/docs (open build/docs/index.html): the pages, the API reference from
# the docstrings, and the tutorials, executed on every build. Any warning fails it (docs/conf.py). -E:
# every page read again, so the tutorials run against today's code even when they did not change.
docs: install
	$(VENV)/bin/sphinx-build -E -W --keep-going -q -b html docs build/docs

bench: install
	$(PY) -m benchmarks

# Before a landing: hand-written wrong lines of the physics and the master, each must fail its tests.
mutants: install
	$(PY) -m benchmarks.mutation_check

dist: install
	$(PY) -m pip wheel --quiet --no-deps -w dist .

clean:
	rm -rf build dist results .pytest_cache *.egg-info
