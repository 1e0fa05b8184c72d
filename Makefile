# Fresh machine: `make demo` or `make test`. Both create .venv when it is missing, with the extras
# the tests exercise (API reference, progress bars, pandas/Parquet tables, the MuJoCo engine); not the peers.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast lint bench docs mutants wheel clean

$(BIN)/python:
	$(PY) -m venv $(VENV)

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e ".[test,video,dask,docs,progress,pandas,sweep]"
	touch $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(BIN)/sns validate networks/simroach2/simroach2.yaml --body bodies/simroach2/simroach2.yaml
	$(BIN)/sns walk --duration 2s --out out/walk
	@echo "demo: SimRoach2 walked; out/walk/ holds walk.npz, walk.mp4, summary.json and the gait report (path, attitude, joints, gait .png)"

# two worker processes, one test file at a time each (pyproject.toml, the test extra)
test: $(STAMP)
	$(BIN)/ruff check sns_compiler tests benchmarks tools
	MPLBACKEND=Agg $(BIN)/python -m pytest -q -n 2 --dist loadfile

test-fast: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -q -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check sns_compiler tests benchmarks tools

bench: $(STAMP)
	$(BIN)/python benchmarks/kernel.py

# HTML API reference (pdoc, the `docs` extra) in docs/api/; --strict: any pdoc warning fails
docs: $(STAMP)
	$(BIN)/python -c "import pdoc" 2>/dev/null || $(BIN)/pip install -q -e ".[docs]"
	$(BIN)/python tools/api_docs.py --out docs/api --strict

# mutation check of our own (tools/mutants.py; not part of CI: about an hour), report in
# tools/mutants_report.md
mutants: $(STAMP)
	nice -n 15 $(BIN)/python tools/mutants.py

# a normal (non-editable) wheel with the shipped data (networks/lib, networks/simroach2,
# bodies/simroach2 copied in by setup.py) in dist/; tests/test_install.py installs one and runs it
wheel: $(STAMP)
	$(BIN)/pip wheel -q --no-deps . -w dist
	rm -rf build

clean:
	rm -rf out build dist *.egg-info
