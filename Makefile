# tubeclimb: every target sets up its own virtualenv (.venv) with pinned dependencies.
# Needs only Python 3.11 on the machine. Units in all outputs: mm and rad.

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
AGENT  ?= md3qn
ENV    ?= square_patch
SEED   ?= 0
ARGS   ?=
STUDY  ?= studies/full.yaml
WORKERS ?= 2
STUDY_DIR ?= docs/results/data

# One BLAS/torch thread: with two, SB3 slows 5-9x whenever another process runs.
export OMP_NUM_THREADS := 1
export MKL_NUM_THREADS := 1

.PHONY: setup test sb3-suite train bench figures tensorboard lint typecheck format clean ablate ablate-quick report

$(STAMP): setup.cfg pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade "pip>=24"
	# The CPU build of torch first: without this pin pip pulls a multi-GB CUDA build.
	$(BIN)/python -m pip install -q torch==2.13.0 -c constraints.txt
	$(BIN)/python -m pip install -q -e '.[dev]' -c constraints.txt
	touch $(STAMP)

setup: $(STAMP)  ## create .venv and install the pinned stack

test: $(STAMP)  ## run the test suite
	$(BIN)/python -m pytest

sb3-suite: $(STAMP)  ## SB3's own DQN tests (from its sdist, cached under runs/) with MD3QN as DQN
	$(BIN)/python tests/sb3_suite/run.py

train: $(STAMP)  ## train MD3QN on the default square training plate, then print its metric table
	$(BIN)/tubeclimb train --agent $(AGENT) --env $(ENV) --seed $(SEED) $(ARGS)
	$(BIN)/tubeclimb evaluate --no-gap "$${TUBECLIMB_RUNS:-runs}/$(AGENT)/$(ENV)_$(SEED)"

ablate: $(STAMP)  ## run a study (STUDY=studies/full.yaml) in WORKERS processes; ARGS="--backend ray"
	$(BIN)/tubeclimb ablate $(STUDY) --workers $(WORKERS) $(ARGS)

ablate-quick: $(STAMP)  ## the whole pipeline, small (studies/quick.yaml), then docs/results.md
	$(BIN)/tubeclimb ablate studies/quick.yaml --workers $(WORKERS) $(ARGS)
	$(BIN)/tubeclimb report "$${TUBECLIMB_RUNS:-runs}/studies/quick" --markdown docs/results.md

report: $(STAMP)  ## docs/results.md from a study folder or summary files (STUDY_DIR=docs/results/data)
	$(BIN)/tubeclimb report $(STUDY_DIR) --markdown docs/results.md

bench: $(STAMP)  ## run every benchmark; JSON results under runs/bench/
	$(BIN)/python bench/run_all.py

figures: $(STAMP)  ## regenerate the README pictures in docs/
	$(BIN)/python -c "from tubeclimb.env.render import save_stance_png; save_stance_png('docs/stance_square_patch.png', task='square_patch', seed=0); save_stance_png('docs/stance_pybullet.png', task='square_patch', seed=0, pybullet=True)"

tensorboard: $(STAMP)  ## serve runs/ on http://127.0.0.1:6006
	$(BIN)/tensorboard --logdir runs --host 127.0.0.1 --port 6006

lint: $(STAMP)
	$(BIN)/ruff check tubeclimb tests bench
	$(BIN)/ruff format --check tubeclimb tests bench

typecheck: $(STAMP)  ## mypy over tubeclimb/ (settings in pyproject.toml)
	$(BIN)/mypy tubeclimb

format: $(STAMP)
	$(BIN)/ruff format tubeclimb tests bench

clean:
	rm -rf $(VENV) *.egg-info .pytest_cache .ruff_cache
