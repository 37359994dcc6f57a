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

.PHONY: demo test test-cross lint bench mutate venv clean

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
	$(BIN)/python -P -c 'from parafoil_sim.model.warm_up import warm_up; \
		print(f"parafoil_sim: model compiled and cached in {warm_up():.1f} s")'  # once per install
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/python -m parafoil_sim.demo

# test/cross_distro needs both venvs: `make test-cross`, not collected here.
test: $(STAMP)
	$(BIN)/python -m pytest -q test --ignore=test/cross_distro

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

bench: $(STAMP)
	@for b in bench/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

# Mutation run over a copy of the model (test/mutation/mutants.py); not part of `make test`.
mutate: $(STAMP)
	$(BIN)/python test/mutation/run_mutants.py

clean:
	rm -rf .venv .venv-kilted build install log
