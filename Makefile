# Two commands for a fresh machine:
#   make run   - set up .venv with what the main job needs and run it: the paper's study
#                (results/mp5-paper/); no test tools, no sweep extras (a .venv of about 430 MB)
#   make test  - add the test extras (every optional extra, the oracles, ruff) to .venv and run
#                the lint and the whole test suite
#   make quick - during development: the tests without the end-to-end ones (-m "not slow")
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
# One stamp per set of extras: `make run` after `make test` installs nothing (the test set
# holds the run set, so its recipe stamps both); `make test` after `make run` adds the extras.
RUN_STAMP := $(VENV)/.installed-run
TEST_STAMP := $(VENV)/.installed-test

.PHONY: run test quick setup browser latex octave clang lint bench clean

define new-venv
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
endef

$(RUN_STAMP): pyproject.toml
	$(new-venv)
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(TEST_STAMP): pyproject.toml
	$(new-venv)
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@ $(RUN_STAMP)

# The browser test (tests/reports/test_html_browser.py) drives Debian's chromium headless.
# As root with apt-get, install it when it is missing; otherwise (or if that fails) do
# nothing: the test then skips, and fails under CI=true.
browser:
	@if ! command -v chromium >/dev/null 2>&1 && [ "$$(id -u)" = 0 ] \
		&& command -v apt-get >/dev/null 2>&1; then \
		echo "installing Debian's chromium for the browser test"; \
		{ apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
			--no-install-recommends chromium >/dev/null; } \
		|| echo "chromium could not be installed: the browser test will skip (fail under CI)"; \
	fi

# The LaTeX test (tests/symbolic/test_latex_document.py) compiles model.tex with pdflatex:
# Debian's texlive-latex-base and texlive-latex-recommended (breqn), about 150 MB, 40 s.
# As root with apt-get, install them when pdflatex is missing; otherwise (or if that fails)
# do nothing: the test then skips, and fails under CI=true.
latex:
	@if ! command -v pdflatex >/dev/null 2>&1 && [ "$$(id -u)" = 0 ] \
		&& command -v apt-get >/dev/null 2>&1; then \
		echo "installing Debian's texlive-latex-base and -recommended for the LaTeX test"; \
		{ apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
			--no-install-recommends texlive-latex-base texlive-latex-recommended \
			>/dev/null; } \
		|| echo "texlive could not be installed: the LaTeX test will skip (fail under CI)"; \
	fi

# The Octave export's test (tests/export/test_octave_code.py) runs the .m files in GNU
# Octave: Debian's octave, about 15 s to install. As root with apt-get, install it when
# octave-cli is missing; otherwise (or if that fails) do nothing: the test then skips,
# and fails under CI=true.
octave:
	@if ! command -v octave-cli >/dev/null 2>&1 && [ "$$(id -u)" = 0 ] \
		&& command -v apt-get >/dev/null 2>&1; then \
		echo "installing Debian's octave for the Octave export's test"; \
		{ apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
			--no-install-recommends octave >/dev/null; } \
		|| echo "octave could not be installed: its test will skip (fail under CI)"; \
	fi

# The C export must compile cleanly under clang as well as gcc (tests/export/test_c_code.py):
# Debian's clang, about 50 MB. Installed like the others; missing, that test skips (fails
# under CI=true).
clang:
	@if ! command -v clang >/dev/null 2>&1 && [ "$$(id -u)" = 0 ] \
		&& command -v apt-get >/dev/null 2>&1; then \
		echo "installing Debian's clang for the C export's test"; \
		{ apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
			--no-install-recommends clang >/dev/null; } \
		|| echo "clang could not be installed: its test will skip (fail under CI)"; \
	fi

setup: $(TEST_STAMP) browser latex octave clang

run: $(RUN_STAMP)
	$(BIN)/robomodel run

lint: $(TEST_STAMP)
	$(BIN)/ruff check src tests benchmarks conftest.py
	$(BIN)/ruff format --check src tests benchmarks conftest.py

# -n auto: one pytest worker per CPU (pytest-xdist). The workers share one kernel cache folder
# (conftest.py), which is safe for concurrent builds (each entry is written whole and renamed
# into place); pyproject.toml's --dist loadgroup keeps the tests of a module that share an
# expensive fixture on one worker (the groups: tests/conftest.py).
test: setup lint
	$(BIN)/python -m pytest -q -n auto

quick: setup
	$(BIN)/python -m pytest -q -x -n auto -m "not slow"

bench: $(TEST_STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	$(BIN)/python benchmarks/bench_numeric.py
	$(BIN)/python benchmarks/bench_derive.py
	$(BIN)/python benchmarks/bench_export.py
	$(BIN)/python benchmarks/bench_sweep.py

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache .hypothesis
