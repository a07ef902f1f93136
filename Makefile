# wbc — every target bootstraps .venv from nothing.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
SCENARIO ?= scenarios/warehouse_pick.yaml

.PHONY: setup demo test bench lint clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev,bench]'
	touch $(STAMP)

setup: $(STAMP)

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

lint: $(STAMP)
	$(BIN)/ruff check wbc viz tests

clean:
	rm -rf $(VENV) runs .pytest_cache
