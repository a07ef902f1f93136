# wbc — every target bootstraps .venv from nothing.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
SCENARIO ?= scenarios/warehouse_pick.yaml
# PlaCo pins pin==3.8.0 (wbc needs pin 4): its own environment, made only by bench-wbc.
PLACO_VENV  := .venv-placo
PLACO_STAMP := $(PLACO_VENV)/.installed

.PHONY: setup demo test bench bench-wbc lint clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev,bench]'
	touch $(STAMP)

setup: $(STAMP)

$(PLACO_STAMP):
	$(PY) -m venv $(PLACO_VENV)
	$(PLACO_VENV)/bin/pip install --quiet --upgrade pip
	$(PLACO_VENV)/bin/pip install --quiet placo==0.10.2
	touch $(PLACO_STAMP)

demo: $(STAMP)
	$(BIN)/wbc run $(SCENARIO) --out runs/demo --force

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	mkdir -p runs/bench
	$(BIN)/wbc bench ik --json runs/bench/ik.json
	$(BIN)/wbc bench ik --robot panda --json runs/bench/ik_panda.json
	$(BIN)/wbc bench astar --json runs/bench/astar.json
	$(BIN)/wbc bench sim --json runs/bench/sim.json
	$(MAKE) bench-wbc

bench-wbc: $(STAMP) $(PLACO_STAMP)
	mkdir -p runs/bench
	$(BIN)/wbc bench wbc --json runs/bench/wbc.json

lint: $(STAMP)
	$(BIN)/ruff check wbc viz tests

clean:
	rm -rf $(VENV) $(PLACO_VENV) runs .pytest_cache
