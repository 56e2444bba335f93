# cw_ros: the two commands a user needs are `make demo` and `make test`; both set up first.
SHELL := /bin/bash
PYTHON ?= python3.11
VENV ?= .venv
WS := source $(VENV)/bin/activate && source install/setup.bash
# make test runs the test files on this many worker processes (pytest-xdist; a file's tests stay
# together, so a module's expensive fixture is built once); 0: in this process, one at a time
TEST_WORKERS ?= 2

.PHONY: setup build test lint demo bench surfaces clean

setup:                 ## venv, pinned requirements, CMake path repair, colcon build (idempotent)
	@PYTHON=$(PYTHON) VENV=$(abspath $(VENV)) bash scripts/setup.sh

build:                 ## rebuild msg_defs/cw_msgs and cw_ros after a change
	@PYTHON=$(PYTHON) VENV=$(abspath $(VENV)) bash scripts/setup.sh --force-build

lint: setup            ## ruff: pyflakes, pycodestyle, pep257 (numpy convention)
	@$(VENV)/bin/ruff check .

test: setup            ## the linter, then the whole test suite with the workspace sourced
	@echo "== lint (ruff)"; $(VENV)/bin/ruff check .; lint=$$?; \
	echo "== tests (pytest, $(TEST_WORKERS) workers)"; $(WS) && python -m pytest -n $(TEST_WORKERS) --dist loadfile $(PYTEST_ARGS); tests=$$?; \
	if [ $$tests -ne 0 ] || [ $$lint -ne 0 ]; then \
	    echo "make test: FAILED (ruff exit $$lint, pytest exit $$tests)"; exit 1; fi

demo: setup            ## replay the shipped storm through the live nodes and print the warnings
	@$(WS) && bash scripts/demo.sh

bench: setup           ## benchmarks (installs the benchmark-only dependencies first)
	@if [ -f bench/requirements.txt ]; then $(VENV)/bin/python -m pip install -q -r bench/requirements.txt; fi
	@$(WS) && for b in bench/bench_*.py; do echo "== $$b"; python $$b || exit 1; done

clean:                 ## remove the build products (keeps .venv)
	rm -rf build install log
