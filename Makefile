# Fresh machine: `make demo` or `make test`. Both create .venv when it is missing.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast lint bench clean

$(BIN)/python:
	$(PY) -m venv $(VENV)

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e ".[test,video,dask]"
	touch $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(BIN)/sns validate networks/examples/half_center.yaml
	$(BIN)/sns run networks/examples/half_center.yaml --duration 5s --record 'hc.*' --out out/half_center.npz
	$(BIN)/sns plot out/half_center.npz --out out/half_center.png
	@echo "demo: wrote out/half_center.npz and out/half_center.png"

test: $(STAMP)
	$(BIN)/ruff check sns_compiler tests benchmarks
	MPLBACKEND=Agg $(BIN)/python -m pytest -q

test-fast: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -q -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check sns_compiler tests benchmarks

bench: $(STAMP)
	$(BIN)/python benchmarks/kernel.py

clean:
	rm -rf out build *.egg-info
