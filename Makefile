# Every target creates .venv and installs what it needs when missing.
PY      ?= python3.11
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
DEVSTAMP:= $(VENV)/.installed-dev
# Exact versions with hashes for Python 3.11 on Linux x86-64 (pyproject.toml keeps ranges).
LOCK    := requirements/run.txt
DEVLOCK := requirements/dev.txt
UV      := uv==0.13.15
PIP     := $(BIN)/python -m pip install -q --require-hashes

.PHONY: run test bench app lint clean lock

$(BIN)/python:
	@command -v $(PY) >/dev/null 2>&1 || { echo "error: $(PY) not found; install Python 3.11 or run 'make PY=python3 ...'"; exit 1; }
	$(PY) -m venv $(VENV)

# The lock holds pip and setuptools too, so the editable install needs nothing unpinned.
$(STAMP): $(LOCK) pyproject.toml | $(BIN)/python
	$(PIP) -r $(LOCK)
	$(BIN)/python -m pip install -q --no-deps --no-build-isolation -e .
	@touch $@

$(DEVSTAMP): $(DEVLOCK) $(STAMP)
	$(PIP) -r $(DEVLOCK)
	@touch $@

# Re-resolve the locks after a change to pyproject.toml or requirements/extra.in (pins that
# still fit are kept; `make lock UPGRADE=1` moves every package to its newest release).
LOCKFLAGS := --generate-hashes --python-version 3.11 --python-platform x86_64-manylinux_2_28 \
	--custom-compile-command "make lock" --quiet $(if $(UPGRADE),--upgrade)
lock: | $(BIN)/python
	$(BIN)/python -m pip install -q "$(UV)"
	$(BIN)/uv pip compile pyproject.toml requirements/extra.in --extra dev $(LOCKFLAGS) -o $(DEVLOCK)
	$(BIN)/uv pip compile pyproject.toml requirements/extra.in -c $(DEVLOCK) $(LOCKFLAGS) -o $(LOCK)

# Install, then rebuild the default data and every stage with DVC, then print a summary.
run: $(STAMP)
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
