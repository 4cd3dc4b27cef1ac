# hwbc — see README.md. `make help` lists the targets.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
export OPENBLAS_NUM_THREADS := 1
export OMP_NUM_THREADS := 1
export MPLBACKEND := Agg

.PHONY: help install lock previews test test-fast check lint reproduce-figures bench clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*##' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  %-20s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml requirements.lock
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --require-hashes -r requirements.lock
	$(PY) -m pip install --quiet --no-deps -e .  # hwbc itself; its dependencies come from the lock
	@echo "compiling the controller's numba kernels (cached afterwards)"
	$(PY) -c 'from hwbc_cli.control.controller import compile_kernels as c; print(f"  {c():.1f} s")'
	touch $(STAMP)

install: $(STAMP)  ## create .venv (if missing) and install hwbc with its dev tools

# The exact versions and hashes of every runtime and dev dependency (Linux x86_64, CPython 3.11), made
# by uv from pyproject.toml's ranges. `make lock` keeps the pinned versions and adds what is new;
# `make lock UPGRADE=1` moves every package to the newest release the ranges allow.
LOCK_FLAGS := --extra dev --generate-hashes --python-version 3.11 --python-platform x86_64-manylinux_2_28 --no-emit-package hwbc
lock: $(STAMP)  ## regenerate requirements.lock (UPGRADE=1: newest releases within pyproject's ranges)
	$(VENV)/bin/uv pip compile pyproject.toml $(LOCK_FLAGS) $(if $(UPGRADE),--upgrade) -o requirements.lock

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

# The paper's five experiments (results/, results/talos/: what `hwbc compare results --check` gates
# on), then the experiments beyond the paper into folders of their own: pushes (issue 17) and a hand on
# a support (results/multi_contact/; hand_on_table_no_hand falls by design, so that batch exits 1).
PAPER := $(addprefix scenarios/,com_step.yaml com_rotation.yaml hand_step.yaml hand_trajectory.yaml hand_loads.yaml)
reproduce-figures: $(STAMP)  ## the paper's scenarios on TORO (results/) and Talos (results/talos/), pushes, multi-contact, previews
	@echo "6 batches, two at a time (one process each: no idle core at a batch's tail); each prints when done"
	$(MAKE) --no-print-directory -j2 --output-sync=target figures-toro figures-talos figures-pushes figures-pushes-talos \
	  figures-multi figures-multi-talos
	$(MAKE) --no-print-directory previews || echo "warning: no previews (hwbc render needs OpenGL: EGL or OSMesa)"
	@cat results/comparison.md
	@echo; echo "## Talos"; echo; cat results/talos/comparison.md

# The batches of reproduce-figures (run two at a time by it; each alone works too).
.PHONY: figures-toro figures-talos figures-pushes figures-pushes-talos figures-multi figures-multi-talos
figures-toro: $(STAMP)
	$(VENV)/bin/hwbc run $(PAPER) --out results -q
	$(VENV)/bin/hwbc compare results --format md > results/comparison.md
figures-talos: $(STAMP)
	$(VENV)/bin/hwbc run $(PAPER) --robot talos --out results/talos -q
	$(VENV)/bin/hwbc compare results/talos --format md > results/talos/comparison.md
figures-pushes: $(STAMP)
	$(VENV)/bin/hwbc run scenarios/push_recovery.yaml --out results/pushes -q
figures-pushes-talos: $(STAMP)
	$(VENV)/bin/hwbc run scenarios/push_recovery.yaml --robot talos --out results/pushes/talos -q
figures-multi: $(STAMP)
	$(VENV)/bin/hwbc run scenarios/multi_contact/ --out results/multi_contact -q || test $$? -eq 1
figures-multi-talos: $(STAMP)
	$(VENV)/bin/hwbc run scenarios/multi_contact/ --robot talos --out results/multi_contact/talos -q || test $$? -eq 1

previews: $(STAMP)  ## the README's animated previews (results/*/preview.gif) from the time series of make reproduce-figures, two at a time
	printf '%s\n' "com_step 1" "hand_step 1" "hand_loads 1" "com_rotation 2" "hand_trajectory 2" | xargs -P 2 -L 1 \
	  sh -c '$(VENV)/bin/hwbc render results/$$0 --out results/$$0/preview.gif --size 320x240 --fps 10 --speed $$1 --no-contacts'

# The shipped sweeps (sweeps/*.yaml) into results/sweeps/<name>/ (parquet, report.md, figures); a few
# minutes each on 2 cores. Finished points are kept: delete a folder to redo it (a new code revision
# gives every point a new id anyway).
SWEEP_WORKERS ?= 2
sweeps: $(STAMP)  ## the robustness sweeps of the paper's claims (results/sweeps/, README "How robust ...")
	@for f in sweeps/*.yaml; do \
	  n=$$(basename $$f .yaml); \
	  echo "== $$n"; \
	  $(VENV)/bin/hwbc sweep $$f --out results/sweeps/$$n --workers $(SWEEP_WORKERS) --quiet || exit $$?; \
	done

bench: $(STAMP)  ## controller tick and closed-loop benchmarks
	$(VENV)/bin/hwbc bench

clean:  ## remove the virtual environment and caches
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
