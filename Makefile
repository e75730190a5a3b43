# Set-up and the two commands of the README. TORCH_SPEC lets CI (and machines with a local CPU wheel) choose
# the torch build; users get whatever pip picks for their platform.
PYTHON ?= python3
VENV ?= .venv
TORCH_SPEC ?= torch
GPU_CHECK_ARGS ?=  # e.g. --out DIR/gpu_check.json --budget-s 200 (make gpu-check)
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo lint test test-all benchmark gpu-check clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet "$(TORCH_SPEC)"
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

install: $(STAMP)

# The main job on the embedded default data: train experiment=quickstart (the data are generated on first use),
# test the best checkpoint, export it (ONNX, torch.export, TorchScript) and print RUN_DIR.
demo: $(STAMP)
	$(BIN)/python -m posenet_lab.train experiment=quickstart

# pycodestyle and pyflakes through ruff (the settings in pyproject.toml): lines of at most 120 characters, no unused
# imports or names.
lint: $(STAMP)
	$(BIN)/python -m ruff check .

# The lint, then one pytest worker per core (pytest-xdist); each worker's torch gets its share of the cores
# (tests/conftest.py).
test: lint
	$(BIN)/python -m pytest -q -n auto

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -n auto -m "slow or not slow"

benchmark: $(STAMP)
	$(BIN)/python -m benchmarks.data_gen
	$(BIN)/python -m benchmarks.models
	$(BIN)/python -m benchmarks.evaluate
	$(BIN)/python -m benchmarks.warp
	$(BIN)/python -m benchmarks.fly

# At most about 5 minutes on whatever GPU it finds (benchmarks/gpu_check.py); without one, a CPU dry run of the same code.
gpu-check: $(STAMP)
	$(BIN)/python -m benchmarks.gpu_check $(GPU_CHECK_ARGS)

clean:
	rm -rf $(VENV) outputs .pytest_cache
