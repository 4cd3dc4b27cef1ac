# hwbc — see README.md. `make help` lists the targets.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
export OPENBLAS_NUM_THREADS := 1
export OMP_NUM_THREADS := 1
export MPLBACKEND := Agg

.PHONY: help install test test-fast check lint reproduce-figures bench clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*##' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  %-20s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	@echo "compiling the controller's numba kernels (cached afterwards)"
	$(PY) -c 'from hwbc_cli.control.controller import compile_kernels as c; print(f"  {c():.1f} s")'
	touch $(STAMP)

install: $(STAMP)  ## create .venv (if missing) and install hwbc with its dev tools

test: $(STAMP)  ## run the whole test suite (what CI runs)
	$(PY) -m pytest -n 2 --dist loadfile

test-fast: $(STAMP)  ## the test suite without the long closed-loop simulations
	$(PY) -m pytest -n 2 --dist loadfile -m "not slow"

lint: $(STAMP)  ## ruff lint + format check, mypy, import-linter contracts (the layers)
	$(VENV)/bin/ruff check hwbc_cli tests robots benchmarks
	$(VENV)/bin/ruff format --check hwbc_cli tests robots benchmarks
	$(VENV)/bin/mypy hwbc_cli
	$(VENV)/bin/lint-imports

check: lint test  ## lint + types + tests

reproduce-figures: $(STAMP)  ## every paper scenario, all variants, on TORO (results/) and Talos (results/talos/)
	$(VENV)/bin/hwbc run scenarios/ --out results --jobs 2
	$(VENV)/bin/hwbc compare results --format md > results/comparison.md
	$(VENV)/bin/hwbc run scenarios/ --robot talos --out results/talos --jobs 2
	$(VENV)/bin/hwbc compare results/talos --format md > results/talos/comparison.md
	@cat results/comparison.md
	@echo; echo "## Talos"; echo; cat results/talos/comparison.md

bench: $(STAMP)  ## controller tick and closed-loop benchmarks
	$(VENV)/bin/hwbc bench

clean:  ## remove the virtual environment and caches
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
