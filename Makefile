# Two commands a new user needs: `make demo` and `make test`. Each sets up .venv when missing.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
# the suite runs on every core, up to 4 (pytest-xdist); a test file stays on one worker, so its
# module fixtures are built once
TEST_PARALLEL := -n auto --maxprocesses 4 --dist loadfile

.PHONY: setup test test-fast demo bench clean

$(BIN)/rsm: pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@echo "compiling the solver's kernels (numba, once: cached in ~/.cache/rsm-apple/numba)"
	$(BIN)/python -c 'import solver.kernels; solver.kernels.warm_up()'
	touch $(BIN)/rsm

setup: $(BIN)/rsm

test: $(BIN)/rsm
	$(BIN)/python -m pytest -q $(TEST_PARALLEL)

test-fast: $(BIN)/rsm
	$(BIN)/python -m pytest -q $(TEST_PARALLEL) -m "not slow"

demo: $(BIN)/rsm
	bash scripts/demo.sh

bench: $(BIN)/rsm
	$(BIN)/python scripts/bench.py $(BENCH)

clean:
	rm -rf $(VENV) build *.egg-info
