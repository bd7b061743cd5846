# shakerdeck: the two commands a newcomer needs are `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.shakerdeck-installed
PIP    := $(BIN)/python -m pip
LAMMPS_PIN := lammps[mpi]==2025.7.22.*
SOURCES := pyproject.toml setup.py $(wildcard custom_pair/*.cpp custom_pair/*.h)
PYTEST_ARGS ?=
DEMO_ARGS ?=

.PHONY: demo test check bench dev sysdeps lint docs clean

# venv + editable install; the install step compiles the plugin (custom_pair/) against the lammps wheel
$(STAMP): $(SOURCES)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q "setuptools>=77" wheel "$(LAMMPS_PIN)"
	$(PIP) install -q --no-build-isolation -e ".[dev]"
	touch $@

dev: $(STAMP)

# system packages the tests need: LIGGGHTS (Debian), SLURM + munge (started by the tests themselves), ffmpeg
# (`shakerdeck movie` to MP4), Chromium (the HTML report opened in a real, headless browser)
sysdeps:
	@command -v liggghts >/dev/null 2>&1 && command -v slurmctld >/dev/null 2>&1 && \
	  command -v ffmpeg >/dev/null 2>&1 && command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  export DEBIAN_FRONTEND=noninteractive; \
	  $$SUDO apt-get update -qq && \
	  $$SUDO apt-get install -y -qq --no-install-recommends liggghts slurmctld slurmd slurm-client munge \
	    ffmpeg chromium >/dev/null; }

# the paper's study, reduced to a few minutes on 2 cores: reproduction-quick/report.html
demo: $(STAMP)
	$(BIN)/shakerdeck reproduce --quick $(DEMO_ARGS)

test: sysdeps $(STAMP)
	$(BIN)/ruff check shakerdeck tests benchmarks setup.py
	$(BIN)/ruff format --check shakerdeck tests benchmarks setup.py
	$(BIN)/python -m sphinx -W --keep-going -q -b html docs/reference docs/_build/html
	$(BIN)/python -m pytest -q $(PYTEST_ARGS)

# before each commit: ruff, mypy on the package (its configuration: pyproject.toml [tool.mypy]) and the fast
# test folders without the `integration` tests (seconds; see CONTRIBUTING.md)
FAST_TESTS := tests/architecture tests/fileio tests/model tests/specification tests/deckcheck tests/deck tests/reference tests/animation \
              tests/comparison tests/regime
check: $(STAMP)
	$(BIN)/ruff check shakerdeck tests benchmarks setup.py
	$(BIN)/ruff format --check shakerdeck tests benchmarks setup.py
	$(BIN)/mypy
	$(BIN)/python -m pytest -q -m "not integration" $(FAST_TESTS) $(PYTEST_ARGS)

# the API reference from the docstrings (Sphinx autodoc + napoleon), offline: docs/_build/html/index.html
docs: $(STAMP)
	$(BIN)/python -m sphinx -W --keep-going -q -b html docs/reference docs/_build/html

bench: $(STAMP)
	$(BIN)/python -m benchmarks

lint: $(STAMP)
	$(BIN)/ruff check shakerdeck tests benchmarks setup.py
	$(BIN)/ruff format --check shakerdeck tests benchmarks setup.py

clean:
	rm -rf build dist *.egg-info shakerdeck/plugins/*.so shakerdeck/plugins/*.json
