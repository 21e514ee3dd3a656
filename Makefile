# granvid — every set-up step lives here so a fresh clone needs nothing by hand.
PY       ?= python3
VENV     ?= .venv
BIN      := $(VENV)/bin
STAMP    := $(VENV)/.granvid-installed
TSTAMP   := $(VENV)/.granvid-test-installed
DEMO_OUT ?= out/demo
PYTEST_ARGS ?=

.PHONY: demo test test-fast bench lint clean venv services weights tables

# Root installs directly; anyone else through sudo (when there is one).
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# Runtime install (editable); re-runs only when pyproject.toml changes.
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e .
	@touch $@

# Test install: torch first (a CPU wheel on local disk; a looser pin pulls CUDA), then extras.
$(TSTAMP): $(STAMP)
	$(BIN)/python -m pip install -q "torch==2.13.0"
	$(BIN)/python -m pip install -q -e ".[test,dl,iot,batch,serve]"
	# Norfair (the mog2-norfair baseline) pins numpy<2 but runs on numpy 2: install it without
	# its pins, its own dependencies from the test extra
	$(BIN)/python -m pip install -q --no-deps "norfair==2.3.0"
	# TrackEval: a test-only HOTA cross-check and the timing peer in benchmarks/hota_timing.py
	$(BIN)/python -m pip install -q --no-deps "trackeval==1.3.0"
	@touch $@

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/granvid demo -o $(DEMO_OUT)

# Services the tests start themselves (the MQTT tests run their own Mosquitto on a free
# loopback port and stop it; the dashboard test its own uvicorn and headless Chromium): only
# the Debian packages are needed.
services:
	@{ command -v mosquitto >/dev/null || [ -x /usr/sbin/mosquitto ]; } && \
	  command -v chromium >/dev/null && command -v chromedriver >/dev/null || { \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends \
	    mosquitto chromium chromium-driver; }

test: $(TSTAMP) services
	$(BIN)/python -m pytest $(PYTEST_ARGS)

test-fast: $(TSTAMP) services
	$(BIN)/python -m pytest -m "not slow" $(PYTEST_ARGS)

bench: $(STAMP)
	$(BIN)/granvid bench all -o out/bench

# The recognizer's shipped weights (src/granvid/recognize/grnet.pt): granvid train's defaults on
# the synthetic scenes and the real dev data (seeded, one thread: the same file every time).
weights: $(TSTAMP)
	$(BIN)/granvid train --data ../shared/data -o build/weights
	cp build/weights/weights.pt src/granvid/recognize/grnet.pt

# every results page's "book's tables beside ours" section, from scratch (slow: minutes;
# needs ../shared/data for the real-sequence rows; not part of `make test`)
tables: $(TSTAMP)
	$(BIN)/python benchmarks/book_tables.py

lint: $(TSTAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks

clean:
	rm -rf $(VENV) out build *.egg-info src/*.egg-info .pytest_cache
