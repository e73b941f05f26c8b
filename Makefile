# Two entry points for a fresh machine: `make train` and `make test`.
# Both create the local virtual environment .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
SCENE ?= FetchPushLabyrinth
METHOD ?= ghgg
ITERATIONS ?= 300
SEED ?= 0
RUN_DIR ?= runs/$(SCENE)-$(METHOD)-s$(SEED)

.PHONY: venv train test test-slow bench clean

$(BIN)/ghgg: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $@

venv: $(BIN)/ghgg

train: venv
	$(BIN)/ghgg train --scene $(SCENE) --method $(METHOD) --iterations $(ITERATIONS) --seed $(SEED) --run-dir $(RUN_DIR)

test: venv
	$(BIN)/python -m pytest -q

test-slow: venv
	$(BIN)/python -m pytest -q -m slow

bench: venv
	$(BIN)/python benchmarks/sim_throughput.py
	$(BIN)/python benchmarks/graph.py
	$(BIN)/python benchmarks/iteration.py

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info
