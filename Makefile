# courtside: `make demo` and `make test` set up everything they need by themselves.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
# Test processes (pytest-xdist): one per core; each test file runs in one process, so its
# module fixtures are built once. `make test TEST_JOBS=0` runs the suite in this process.
TEST_JOBS ?= 2
SYSSTAMP := $(VENV)/.system-stamp

# Debian packages: open3d needs libusb; Qt's xcb platform and OpenGL tests need the rest.
DEBIAN_PACKAGES := libusb-1.0-0 libgl1 libegl1 libglib2.0-0 libfontconfig1 libdbus-1-3 \
	libxkbcommon0 libxkbcommon-x11-0 libxcb-cursor0 libxcb-icccm4 libxcb-image0 \
	libxcb-keysyms1 libxcb-randr0 libxcb-render-util0 libxcb-shape0 libxcb-xinerama0 \
	libxcb-xkb1 libx11-xcb1 libgl1-mesa-dri xvfb xauth

.PHONY: demo test fuzz lint bench bench-deps setup system-deps clean

setup: $(STAMP)

system-deps: $(SYSSTAMP)

$(SYSSTAMP):
	@missing=""; for p in $(DEBIAN_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "courtside: installing Debian packages:$$missing"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing >/dev/null; \
	fi
	@mkdir -p $(VENV) && touch $@

$(STAMP): pyproject.toml setup.py | $(SYSSTAMP)
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	@touch $@

demo: $(STAMP)
	@if [ -n "$$DISPLAY" ] && $(PY) -c "import courtside.app.main" 2>/dev/null; then \
	  $(VENV)/bin/courtside gui; \
	else \
	  $(VENV)/bin/courtside demo --out demo-out; \
	fi

test: $(STAMP)
	$(VENV)/bin/ruff check $(wildcard core app widgets tests bench tools)
	$(VENV)/bin/lint-imports
	QT_QPA_PLATFORM=offscreen $(PY) -m pytest -q -n $(TEST_JOBS) --dist loadfile --durations=15

# A longer fuzz campaign of every file loader than the one `make test` runs.
fuzz: $(STAMP)
	COURTSIDE_FUZZ_EXAMPLES=3000 QT_QPA_PLATFORM=offscreen $(PY) -m pytest -q \
	  --hypothesis-show-statistics tests/test_fuzz_loaders.py

lint: $(STAMP)
	$(VENV)/bin/ruff check $(wildcard core app widgets tests bench tools)
	$(VENV)/bin/lint-imports

# mrcal, the calibration benchmarks' second reference (Debian's packages, for the system
# Python; the benchmarks run it as a command). Optional: where it does not install, the
# benchmarks say so and compare with OpenCV alone.
BENCH_PACKAGES := mrcal python3-mrcal

bench-deps:
	@missing=""; for p in $(BENCH_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ] && command -v apt-get >/dev/null; then \
	  echo "courtside: installing Debian packages for the benchmarks:$$missing"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi; \
	  ($$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing >/dev/null) \
	    || echo "courtside: mrcal did not install; the benchmarks compare with OpenCV alone"; \
	fi

# Every benchmark in turn (their shared modules are in bench/support/); each writes
# bench-out/NAME.json and ends with a line "RESULT NAME: ... PASS|FAIL". Stops at the first
# benchmark that misses a target (or fails to run), after the results so far.
bench: $(STAMP) bench-deps
	@mkdir -p bench-out; rm -f bench-out/results.txt; status=0; \
	for b in bench/*.py; do \
	  name=$$(basename $$b .py); echo "== $$b"; \
	  PYTHONUNBUFFERED=1 $(PY) $$b 2>&1 | tee bench-out/$$name.log; rc=$${PIPESTATUS[0]}; \
	  if ! grep '^RESULT ' bench-out/$$name.log >> bench-out/results.txt; then \
	    echo "RESULT $$name: no result line (exit code $$rc) => FAIL" >> bench-out/results.txt; \
	    rc=1; \
	  fi; \
	  if [ $$rc -ne 0 ]; then status=1; break; fi; \
	done; \
	echo "== results"; cat bench-out/results.txt; exit $$status

clean:
	rm -rf $(VENV) demo-out bench-out .pytest_cache build courtside.egg-info
