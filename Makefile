# parafoil_sim: every target sets up the virtual environment it needs from nothing.
SHELL := /bin/bash
PYTHON ?= python3
# ROS 2 distribution: jazzy (the LTS, default) or kilted. Each has its own venv and pins, since
# the ros-jazzy-* wheels pin the same unprefixed ros-* names that Kilted uses.
ROS_DISTRO ?= jazzy
ifeq ($(ROS_DISTRO),jazzy)
VENV ?= .venv
REQUIREMENTS := requirements.txt
else ifeq ($(ROS_DISTRO),kilted)
VENV ?= .venv-kilted
REQUIREMENTS := requirements-kilted.txt
else
$(error ROS_DISTRO=$(ROS_DISTRO): choose jazzy (default) or kilted)
endif
VENV_ABS := $(abspath $(VENV))
BIN := $(VENV_ABS)/bin
STAMP := $(VENV)/.installed

# The ament index of the PyPI ROS 2 wheels lives in the venv prefix; the package installs its
# own marker there too, so `get_package_share_directory` finds both.
export AMENT_PREFIX_PATH := $(VENV_ABS)$(if $(AMENT_PREFIX_PATH),:$(AMENT_PREFIX_PATH),)
export RMW_IMPLEMENTATION ?= rmw_fastrtps_cpp
export MPLBACKEND ?= Agg
export PATH := $(BIN):$(PATH)

.PHONY: demo test test-cross lint bench mutate venv clean live-clients chromium

venv: $(STAMP)

REQS_STAMP := $(VENV)/.requirements
SOURCES := $(shell find parafoil_sim -name '*.py') $(wildcard config/* launch/*) setup.py setup.cfg \
	package.xml

$(REQS_STAMP): $(REQUIREMENTS)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r $(REQUIREMENTS)
	touch $(REQS_STAMP)

# A regular (wheel) install, as on a ROS 2 install: console scripts in bin/, package.xml,
# config/ and the ament index marker under share/. Re-run whenever a source file changes.
$(STAMP): $(REQS_STAMP) $(SOURCES)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps \
		--no-build-isolation --force-reinstall .
	rm -rf build *.egg-info
	$(BIN)/python -P -c 'from parafoil_sim.model.warm_up import warm_up, warm_up_fleet; \
		print(f"parafoil_sim: model compiled and cached in {warm_up() + warm_up_fleet():.1f} s")'
	$(BIN)/python -P -c 'from parafoil_sim.guidance.controller import warm_up_homing_batch; \
		print(f"parafoil_sim: batch law compiled and cached in {warm_up_homing_batch():.1f} s")'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/python -m parafoil_sim.demo

# The live view's test clients (test/live/test_live_view.py, bench/bench_live_view.py): Foxglove's
# protocol client and ROS 2 decoder from npm at the versions of package-lock.json (`npm ci`), the
# browser page bundled offline by esbuild, and Debian's chromium. Each step runs only when its
# output is missing or older than its inputs, so a second `make test` costs nothing here.
LIVE_CLIENT := test/live_client
LIVE_MODULES := $(LIVE_CLIENT)/node_modules/.package-lock.json
LIVE_BUNDLE := $(LIVE_CLIENT)/dist/page.bundle.js

$(LIVE_MODULES): $(LIVE_CLIENT)/package.json $(LIVE_CLIENT)/package-lock.json
	cd $(LIVE_CLIENT) && npm ci --no-audit --no-fund --loglevel=error
	touch $@

$(LIVE_BUNDLE): $(LIVE_MODULES) $(LIVE_CLIENT)/page.js $(LIVE_CLIENT)/decode.js
	cd $(LIVE_CLIENT) && npm run --silent bundle -- --log-level=warning

# Debian's chromium for the browser test, installed when missing (CI runs as root on a fresh
# machine); no downloaded browser builds.
chromium:
	@command -v chromium >/dev/null || { \
		echo 'installing chromium (Debian package) for test/live/test_live_view.py'; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; }

live-clients: $(LIVE_BUNDLE) chromium

# test/cross_distro needs both venvs: `make test-cross`, not collected here. Two pytest-xdist
# workers (one a core here): the tests that start ROS processes or measure rates, budgets and
# races form one xdist group (test/suite_groups.py) and run one after another on one worker.
TEST_WORKERS ?= 2
# `python -P`: the tests import the installed package (whose model `make venv` compiled and
# cached), not the source tree a plain `python -m` would put first on sys.path.
test: $(STAMP) live-clients
	$(BIN)/python -P -m pytest -q -n $(TEST_WORKERS) --dist loadgroup test --ignore=test/cross_distro

# A Kilted node driven by the Jazzy client, a Jazzy node recorded by the Kilted recorder
# (Fast DDS 2.14 and 3.2 on localhost). Each process starts with only PATH and the domain.
test-cross:
	$(MAKE) venv ROS_DISTRO=jazzy
	$(MAKE) venv ROS_DISTRO=kilted
	JAZZY_BIN=$(abspath .venv)/bin KILTED_BIN=$(abspath .venv-kilted)/bin \
		$(abspath .venv)/bin/python -m pytest -q test/cross_distro

lint: $(STAMP)
	$(BIN)/ruff check parafoil_sim test bench
	$(BIN)/ruff format --check parafoil_sim test bench

bench: $(STAMP) live-clients
	@for b in bench/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

# Mutation run over a copy of the model (test/mutation/mutants.py); not part of `make test`.
mutate: $(STAMP)
	$(BIN)/python test/mutation/run_mutants.py

clean:
	rm -rf .venv .venv-kilted build install log
