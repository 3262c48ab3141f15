# rmc: every target sets itself up; `make demo` and `make test` work on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-all bench fuzz clean toolchain firmware venv

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	touch $@

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/rmc table2 --out results/table2
	$(VENV)/bin/rmc sweep --trajectory eight --out results/table2

test: $(STAMP) toolchain
	$(PY) -m pytest -q -n auto -m "not slow"

test-all: $(STAMP) toolchain
	$(PY) -m pytest -q -n auto

# the benchmarks write results/ (RESULTS.md and results.json)
bench: $(STAMP) toolchain
	$(PY) -m bench.ik_bench
	$(PY) -m bench.firmware_report
	$(PY) -m bench.firmware_pil
	$(PY) -m bench.table2_bench
	$(PY) -m bench.c_step_bench
	$(PY) -m bench.fx_accuracy
	$(PY) -m bench.kernels_bench
	$(PY) -m bench.robots_bench
	$(PY) -m bench.montecarlo_bench

# the long sanitizer fuzz of every generated controller of the registry (make test runs short ones)
fuzz: $(STAMP) toolchain
	$(PY) -m rmc.host.ctools fuzz 1000000 2026

# Debian packages the firmware and the generated folders' builds need, installed only when missing: the Cortex-M
# cross toolchain (gcc-arm-none-eabi, newlib) and cmake.
toolchain:
	@(command -v arm-none-eabi-gcc >/dev/null 2>&1 && arm-none-eabi-gcc -print-file-name=nano.specs | grep -q / \
	  && command -v cmake >/dev/null 2>&1) \
	|| (apt-get update && apt-get install -y gcc-arm-none-eabi libnewlib-arm-none-eabi cmake)

# One bare-metal image: make firmware CPU=cortex-m0plus|cortex-m3|cortex-m4f VARIANT=fixed|float|double LAW=resolved|resolved_fd|pinv ROBOT=jr2
CPU ?= cortex-m0plus
VARIANT ?= fixed
LAW ?= resolved
ROBOT ?= jr2
firmware: $(STAMP) toolchain
	$(PY) -m rmc.firmware.build --cpu $(CPU) --variant $(VARIANT) --law $(LAW) --robot $(ROBOT)

clean:
	rm -rf build dist *.egg-info .pytest_cache
