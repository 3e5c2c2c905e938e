# Every target creates .venv and installs what it needs when missing.
PY      ?= python3.11
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
DEVSTAMP:= $(VENV)/.installed-dev

.PHONY: run test bench app lint clean

$(BIN)/python:
	@command -v $(PY) >/dev/null 2>&1 || { echo "error: $(PY) not found; install Python 3.11 or run 'make PY=python3 ...'"; exit 1; }
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install -q -e .
	@touch $@

$(DEVSTAMP): pyproject.toml $(STAMP)
	$(BIN)/pip install -q -e '.[dev]'
	@touch $@

# Install, then rebuild the default data and every stage with DVC, then print a summary.
run: $(STAMP)
	$(BIN)/ringside labels --init
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/dvc repro
	$(BIN)/ringside summary

# The browser tests drive Debian's chromium (Playwright never downloads a browser here).
CHROMIUM := /usr/bin/chromium
$(CHROMIUM):
	@command -v apt-get >/dev/null || { echo "error: chromium is missing and apt-get is not available; install chromium"; exit 1; }
	apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null

test: $(DEVSTAMP) $(CHROMIUM)
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/python -m pytest -q

lint: $(DEVSTAMP)
	$(BIN)/ruff check pipeline planner annotate_app tests bench

# Benchmarks read the default data (the app's figures): build it first if needed.
bench: $(DEVSTAMP)
	$(BIN)/ringside labels --init
	PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/dvc repro -q
	$(BIN)/python -m bench.run

# The annotation app on the data folder in RINGSIDE_DATA (default data/), on 127.0.0.1 only.
# APP_ADDRESS=0.0.0.0 serves it to the network, which needs RINGSIDE_APP_USERS (a login).
APP_ADDRESS ?= $(or $(RINGSIDE_APP_ADDRESS),127.0.0.1)
APP_PORT    ?= 8501
app: $(STAMP)
	$(BIN)/ringside labels --init --labels "$${RINGSIDE_DATA:-data}/labels"
	$(BIN)/python -m annotate_app serve --address $(APP_ADDRESS) --port $(APP_PORT)

clean:
	rm -rf $(VENV) data/interim data/curated data/bouts .pytest_cache
