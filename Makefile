# depth_denoise: `make demo` runs the default pipeline, `make test` runs the tests.
# Both set up .venv first (once; again only when pyproject.toml changes).

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

# Kedro telemetry never sends anything (the committed .telemetry file says so too).
export KEDRO_DISABLE_TELEMETRY := true

.PHONY: setup demo test bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@# Open3D needs libusb-1.0 at import time
	@ldconfig -p | grep -q 'libusb-1.0.so.0' || { $(SUDO) apt-get update -qq && $(SUDO) apt-get install -y -qq libusb-1.0-0; }
	@[ -x $(BIN)/python ] || $(PYTHON) -m venv $(VENV)
	@# torch is pinned to 2.13.0 in pyproject.toml: the CPU build, not a multi-GB CUDA one
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	@touch $@

demo: setup
	$(BIN)/kedro run
	@$(BIN)/depth-denoise report

test: setup
	@# the scale-out tests start a throwaway PostgreSQL server (Debian's package)
	@ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1 || { $(SUDO) apt-get update -qq && $(SUDO) apt-get install -y -qq postgresql; }
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -n auto --dist worksteal

bench: setup
	$(BIN)/python bench/demo.py  # make demo's kedro run as a record (docs/results.md); the benches below read its data
	$(BIN)/python bench/align.py
	$(BIN)/python bench/simulate.py
	$(BIN)/python bench/calibration.py
	$(BIN)/python bench/masking.py
	$(BIN)/python bench/augmentation.py
	$(BIN)/python bench/paper_scale.py 32  # --env paper on 32 full-size frames, extrapolated to 1024
	$(BIN)/python bench/predict.py
	$(BIN)/python bench/train.py throughput  # "compare" and "seeds" retrain on the demo's data (run by hand)
	$(BIN)/python bench/train.py loader
	$(BIN)/python bench/report.py  # docs/benchmarks.md, docs/results.md and the README's table from bench/results/

clean:
	rm -rf $(VENV)
