# Set-up and checks. `make run` and `make test` are the README's two commands; both create
# the virtual environment on first use and are cheap to run again.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.dadyn-installed
# pytest-xdist: one worker a core the process may use, at most 4 (each worker loads torch; a
# container may see more cores than it is given); each group of tests that shares a trained
# fixture or a module (tests/conftest.py) runs on one worker, the docs tier's pages spread over all.
WORKERS ?= $(shell $(PYTHON) -c "import os; print(max(1, min(4, len(os.sched_getaffinity(0)))))")
XDIST ?= -n $(WORKERS) --dist loadgroup

.PHONY: install run test test-fast test-docs lint format bench

# The CPU wheel goes first: the pin in pyproject.toml then admits nothing newer (no CUDA build).
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)

	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

run: install
	$(BIN)/dadyn run --source ucat --target microcat --aligner mmd --force

test: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/pytest -q $(XDIST)

# The edit loop: everything but the tests marked slow (end-to-end runs, process pools,
# Monte-Carlo checks). CI runs `make test`, which runs them all.
test-fast: install
	$(BIN)/pytest -q -m "not slow" $(XDIST)

# The docs tier alone: every bash, python and console block of README.md and docs/*.md, run
# at tiny scale in a scratch folder (tests/docs), a page a worker at a time; -rA prints
# each page's tally of blocks run and skipped. `make test` runs it too.
test-docs: install
	$(BIN)/pytest -q -m docs $(XDIST) -rA

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: install
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: install
	$(BIN)/pytest benchmarks --benchmark-enable -q
