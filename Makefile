# rmc: every target sets itself up; `make demo` and `make test` work on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-all bench fuzz clean toolchain firmware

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
	$(PY) -m pytest -q -m "not slow"

test-all: $(STAMP) toolchain
	$(PY) -m pytest -q

bench: $(STAMP) toolchain
	$(PY) -m bench.ik_bench
	$(PY) -m bench.firmware_report
	$(PY) -m bench.firmware_pil
	$(PY) -m bench.table2_bench
	$(PY) -m bench.c_step_bench
	$(PY) -m bench.fx_accuracy

# the long sanitizer fuzz of both fixed-point steps (make test runs short ones)
fuzz: $(STAMP) toolchain
	$(PY) -m host.fx_ctools fuzz 1000000 2026 resolved
	$(PY) -m host.fx_ctools fuzz 1000000 2026 resolved_fd

# The Cortex-M cross toolchain (Debian packages), installed only when missing.
toolchain:
	@(command -v arm-none-eabi-gcc >/dev/null 2>&1 && arm-none-eabi-gcc -print-file-name=nano.specs | grep -q /) \
	|| (apt-get update && apt-get install -y gcc-arm-none-eabi libnewlib-arm-none-eabi)

# One bare-metal image: make firmware CPU=cortex-m0plus|cortex-m3|cortex-m4f VARIANT=fixed|float|double LAW=resolved|pinv
CPU ?= cortex-m0plus
VARIANT ?= fixed
LAW ?= resolved
firmware: $(STAMP) toolchain
	$(PY) -m firmware.build --cpu $(CPU) --variant $(VARIANT) --law $(LAW)

clean:
	rm -rf build dist *.egg-info .pytest_cache
