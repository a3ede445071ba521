# Quick start: `make demo` reproduces the dissertation, `make test` runs the suite.
# Both create .venv on first use; only Python >= 3.11 and make are needed.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test bench clean venv

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet --no-compile -e '.[test,dask,video,studio]'
	@# the bytecode on every core (pip compiles one file at a time); like pip, a file that does not compile is skipped
	$(BIN)/python -m compileall -q -j 0 $(VENV)/lib > /dev/null || true
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/robustarm reproduce --out out/

test: $(STAMP)
	$(BIN)/lint-imports
	$(BIN)/python -m pytest -q -n auto --maxschedchunk=2 --durations=25

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[bench]' || echo "mujoco did not install: its peer row is skipped"
	$(BIN)/python bench/run.py

clean:
	rm -rf $(VENV) out build *.egg-info src/*.egg-info .pytest_cache .hypothesis
