# wbc — every target bootstraps .venv from nothing, with only what it needs:
#   make demo   the package alone (no test tools, no benchmark peers)
#   make test   + the test extra (pytest, hypothesis, ruff, mypy, playwright, yourdfpy, rosbags,
#               ray, and mujoco: the independent simulator the tests compare against)
#   make setup  the full development environment (.[dev]: tests, docs, benchmarks and their peers)
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
SCENARIO ?= scenarios/warehouse_pick.yaml
# PlaCo pins pin==3.8.0 (wbc needs pin 4): its own environment, made only by bench-wbc.
PLACO_VENV  := .venv-placo
PLACO_STAMP := $(PLACO_VENV)/.installed

.PHONY: setup demo test fuzz bench bench-wbc lint docs clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

$(VENV)/.demo: pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e .
	touch $@

$(VENV)/.test: pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e '.[test]'
	touch $@ $(VENV)/.demo

$(VENV)/.docs: pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e '.[docs]'
	touch $@ $(VENV)/.demo

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $@ $(VENV)/.test $(VENV)/.docs $(VENV)/.demo

setup: $(STAMP)

$(PLACO_STAMP):
	$(PY) -m venv $(PLACO_VENV)
	$(PLACO_VENV)/bin/pip install --quiet --upgrade pip
	$(PLACO_VENV)/bin/pip install --quiet placo==0.10.2
	touch $(PLACO_STAMP)

demo: $(VENV)/.demo
	$(BIN)/wbc run $(SCENARIO) --out runs/demo --force

test: $(VENV)/.test
	$(BIN)/python -m pytest

# Long property run of the scenario loader: 3 x 7,000 generated inputs (random bytes, random
# YAML, mutations of the demo), each <= 1 MiB, <= 10 s, peak memory <= 1 GiB.
fuzz: $(STAMP)
	$(BIN)/python tests/fuzz_scenarios.py --examples 7000

bench: $(STAMP)
	mkdir -p runs/bench
	$(BIN)/wbc bench ik --json runs/bench/ik.json
	$(BIN)/wbc bench ik --robot panda --json runs/bench/ik_panda.json
	$(BIN)/wbc bench astar --json runs/bench/astar.json
	$(BIN)/wbc bench sim --json runs/bench/sim.json
	$(BIN)/wbc bench collision --demo --json runs/bench/collision.json
	$(MAKE) bench-wbc

bench-wbc: $(STAMP) $(PLACO_STAMP)
	mkdir -p runs/bench
	$(BIN)/wbc bench wbc --json runs/bench/wbc.json

lint: $(VENV)/.test
	$(BIN)/ruff check wbc viz tests examples
	$(BIN)/mypy wbc viz

# Every public module (wbc's and wbc.viz's __all__ name objects, so the modules are listed here).
DOC_MODULES = $(BIN)/python -c "import pkgutil, wbc, wbc.viz; print(' '.join(['wbc', \
	'wbc.scenarios'] + [m.name for p in (wbc, wbc.viz) for m in pkgutil.iter_modules(p.__path__, \
	p.__name__ + '.') if not m.name.split('.')[-1].startswith('_')]))"

docs: $(VENV)/.docs
	$(BIN)/pdoc --docformat google --output-directory docs/api $$($(DOC_MODULES))
	@echo "API reference: docs/api/index.html"

clean:
	rm -rf $(VENV) $(PLACO_VENV) runs .pytest_cache docs/api
