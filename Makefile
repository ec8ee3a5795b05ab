# Two commands for a fresh machine:
#   make run   - set up .venv and run the main job: the paper's study (results/mp5-paper/)
#   make test  - set up .venv and run the lint and the whole test suite
#   make quick - during development: the tests without the end-to-end ones (-m "not slow")
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test quick setup lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

run: $(STAMP)
	$(BIN)/robomodel run

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks conftest.py
	$(BIN)/ruff format --check src tests benchmarks conftest.py

test: $(STAMP) lint
	$(BIN)/python -m pytest -q

quick: $(STAMP)
	$(BIN)/python -m pytest -q -x -m "not slow"

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_numeric.py
	$(BIN)/python benchmarks/bench_derive.py

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache .hypothesis
