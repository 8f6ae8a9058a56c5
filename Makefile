# seqq: two commands do everything on a machine with python3, make and npm.
#   make reproduce   reproduce the paper into results/paper (installs what it needs;
#                    ARGS=--all adds the hull rule, the ablation and the team sizes)
#   make test        the whole test suite, slow and browser checks included, plus ruff, on the
#                    newest Python here with the newest Mesa 3.x; then the suite again with the
#                    Mesa engine as the models' default; then, when the newest Python is 3.12
#                    or newer, on Mesa 3.4 (the oldest Python 3.12+ here) and on Mesa 3.3.1
#                    (the Mesa of Python 3.11)
#
# The Python: the newest 3.11-3.13 on the machine (scripts/pick-python). Another one:
#   make PYTHON=python3.11 VENV=.venv-3.11 reproduce
PYTHON       ?= $(shell scripts/pick-python newest || echo python3)
VENV         ?= .venv
PY            = $(VENV)/bin/python
STAMP         = $(VENV)/.installed
# the Mesa 3.3.1 leg of `make test`
PYTHON_MESA33 ?= $(shell scripts/pick-python mesa3.3 || echo python3)
VENV_MESA33   ?= .venv-mesa3.3
PY_MESA33     = $(VENV_MESA33)/bin/python
STAMP_MESA33  = $(VENV_MESA33)/.installed
# the Mesa 3.4 leg: the oldest Python 3.12+ here (none: the leg is skipped)
PYTHON_MESA34 ?= $(shell scripts/pick-python mesa3.4)
VENV_MESA34   ?= .venv-mesa3.4
PY_MESA34     = $(VENV_MESA34)/bin/python
STAMP_MESA34  = $(VENV_MESA34)/.installed
ASSETS        = .cache/solara-assets

.PHONY: install reproduce test test-newest test-mesa34 test-mesa33 test-fast lint format app bench clean

# a venv of another Python (an older checkout's) is built anew
same_python = [ ! -x $(1)/bin/python ] || [ "$$($(1)/bin/python -c 'import sys; print(sys.version_info[:2])')" = "$$($(2) -c 'import sys; print(sys.version_info[:2])')" ] || rm -rf $(1)

$(STAMP): pyproject.toml
	@$(call same_python,$(VENV),$(PYTHON))
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -e ".[dev,dask,sisl]"
	$(PY) -m models.pursuit.warmup
	touch $(STAMP)

$(STAMP_MESA33): pyproject.toml
	@$(call same_python,$(VENV_MESA33),$(PYTHON_MESA33))
	$(PYTHON_MESA33) -m venv $(VENV_MESA33)
	$(PY_MESA33) -m pip install --quiet -e ".[dev,dask,sisl]" "mesa==3.3.1" "ipyvuetify<3" "ipyvue<3"
	$(PY_MESA33) -m models.pursuit.warmup
	touch $(STAMP_MESA33)

$(STAMP_MESA34): pyproject.toml
	@$(call same_python,$(VENV_MESA34),$(PYTHON_MESA34))
	$(PYTHON_MESA34) -m venv $(VENV_MESA34)
	$(PY_MESA34) -m pip install --quiet -e ".[dev,dask]" "mesa>=3.4,<3.5" "pettingzoo>=1.26,<1.27"
	$(PY_MESA34) -m models.pursuit.warmup
	touch $(STAMP_MESA34)

install: $(STAMP)

reproduce: $(STAMP)
	$(VENV)/bin/seqq reproduce $(ARGS)

test: test-newest test-mesa34 test-mesa33

test-newest: $(STAMP)
	@if [ -x scripts/solara-assets ]; then scripts/solara-assets $(ASSETS); fi
	$(PY) -m ruff check .
	@start=$$(date +%s); \
	  $(PY) -m pytest --slow $(ARGS) && $(PY) -m pytest -q --engine mesa $(ARGS); status=$$?; \
	  echo "make test: the suite on $$($(PY) -c 'import mesa, platform; print(f"Mesa {mesa.__version__}, Python {platform.python_version()}")') took $$(( $$(date +%s) - start )) s"; \
	  exit $$status

# Mesa 3.4, whose clock moves with each step but has no event list yet (3.5's), and PettingZoo
# 1.26 (the newest that AgileRL allows) without the sisl extra: the suite but the browser and
# slow checks, which the newest leg runs (the golden digests run here too)
test-mesa34:
	@if [ -z "$(PYTHON_MESA34)" ]; then \
	  echo "make test: no Python 3.12 or newer here, so no Mesa 3.4 leg"; \
	else \
	  $(MAKE) --no-print-directory $(STAMP_MESA34) && start=$$(date +%s) && \
	  { $(PY_MESA34) -m pytest -q -m "not browser" $(ARGS); status=$$?; \
	    echo "make test: the suite on Mesa $$($(PY_MESA34) -c 'import mesa, platform; print(f"{mesa.__version__}, Python {platform.python_version()}")') took $$(( $$(date +%s) - start )) s"; \
	    exit $$status; }; \
	fi

# Mesa 3.3.1 on the oldest Python here: the whole suite but the browser checks, which the
# newest leg runs (the golden runs, the same digests, and the slow checks run on both)
test-mesa33:
	@if [ "$$($(PY) -c 'import sys; print(sys.version_info >= (3, 12))')" != True ]; then \
	  echo "make test: the suite above ran on Mesa 3.3 already (Python 3.11)"; \
	else \
	  $(MAKE) --no-print-directory $(STAMP_MESA33) && start=$$(date +%s) && \
	  { $(PY_MESA33) -m pytest -q --slow -m "not browser" $(ARGS); status=$$?; \
	    echo "make test: the suite on Mesa 3.3.1, Python $$($(PY_MESA33) -c 'import platform; print(platform.python_version())') took $$(( $$(date +%s) - start )) s"; \
	    exit $$status; }; \
	fi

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
	rm -rf $(VENV) $(VENV_MESA33) $(VENV_MESA34) .pytest_cache .ruff_cache
