# seqq: two commands do everything on a machine with python3, make and npm.
#   make reproduce   reproduce the paper into results/paper (installs what it needs;
#                    ARGS=--all adds the hull rule and the ablation)
#   make test        the whole test suite, slow and browser checks included, plus ruff;
#                    then the suite again with the Mesa engine as the models' default
PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed
ASSETS  = .cache/solara-assets

.PHONY: install reproduce test test-fast lint format app bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -e ".[dev,dask]"
	$(PY) -m models.pursuit.warmup
	touch $(STAMP)

install: $(STAMP)

reproduce: $(STAMP)
	$(VENV)/bin/seqq reproduce $(ARGS)

test: $(STAMP)
	@if [ -x scripts/solara-assets ]; then scripts/solara-assets $(ASSETS); fi
	$(PY) -m ruff check .
	$(PY) -m pytest --slow $(ARGS)
	$(PY) -m pytest -q --engine mesa $(ARGS)

test-fast: $(STAMP)
	$(PY) -m pytest -q $(ARGS)

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

format: $(STAMP)
	$(PY) -m ruff format .

app: $(STAMP)
	$(VENV)/bin/solara run models/pursuit/app.py

bench: $(STAMP)
	$(PY) -m benchmarks.bench $(ARGS)

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
