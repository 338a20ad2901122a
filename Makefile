# seg_env: `make test` creates .venv, installs the project and runs ruff and pytest.
PYTHON ?= python3.11
VENV ?= .venv
# The one place that picks torch: the CPU build that lies on this machine's disk. A plain
# `torch` requirement would pull a multi-GB CUDA build. Override: make TORCH_SPEC='torch==X'.
TORCH_SPEC ?= torch==2.13.0
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install test lint format demo images bench baselines generalisation clean

install: $(STAMP)

$(STAMP): pyproject.toml Makefile
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "$(PYTHON) not found; set PYTHON=..."; exit 2; }
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet "$(TORCH_SPEC)"
	$(PY) -m pip install --quiet -e ".[dev,dem,ray,zoo,torchrl,minari]" "$(TORCH_SPEC)"
	touch $(STAMP)

lint: install
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

test: lint
	$(PY) -m pytest -q

# The default paper scenario (fig14_medium) into runs/fig14_medium/: CSV, PNGs, GIF, plot.
demo: install
	$(VENV)/bin/seg-env simulate

# The README's pictures: the demo's output, copied into docs/images/.
images: demo
	mkdir -p docs/images
	cp runs/fig14_medium/snapshot_initial.png runs/fig14_medium/snapshot_cycle0100.png \
	   runs/fig14_medium/snapshot_final.png runs/fig14_medium/run.gif \
	   runs/fig14_medium/heights.png docs/images/

# Speed figures, measured in one run on one core (pinned with taskset where it exists).
PIN := $(shell command -v taskset >/dev/null 2>&1 && echo taskset -c 0)
bench: install
	OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1 $(PIN) $(PY) benchmarks/engine.py
	OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=1 $(PIN) $(PY) benchmarks/env.py
	OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=2 $(PY) benchmarks/vector.py
	OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=2 $(PY) benchmarks/wrappers.py
	OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=2 $(PY) benchmarks/rules.py
	NUMBA_NUM_THREADS=2 $(PY) benchmarks/ppo.py
	OPENBLAS_NUM_THREADS=1 NUMBA_NUM_THREADS=2 $(PY) benchmarks/mpc.py
	OPENBLAS_NUM_THREADS=1 $(PY) benchmarks/ray_backend.py

# PPO on both tasks and every schedule on the evaluation seeds -> docs/benchmarks.md.
baselines: install
	$(PY) -m seg_env.agents.report

# PPO with and without domain randomisation, scored on every split of two generalisation
# suites -> the "Generalisation" section of docs/benchmarks.md (make baselines keeps it).
generalisation: install
	$(PY) -m seg_env.agents.generalisation

format: install
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

clean:
	rm -rf $(VENV) runs .pytest_cache .ruff_cache .hypothesis
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
