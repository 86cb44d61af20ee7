# cable_transport: set-up, build, test, demo.
#
# Every step is guarded by a stamp file under .venv/.stamps, rebuilt only when its
# inputs change: a second `make test` reinstalls and rebuilds nothing.
#
#   make test     set up (venv, msgs, packages), pytest, colcon build check, Dockerfile lint
#   make demo     set up, run the closed-loop demo (.venv/bin/ct_demo)
#
# ROS 2 Jazzy comes from PyPI (ros-jazzy-* wheels); see /work/shared/ROS_FROM_PYPI.md.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:
MAKEFLAGS += --no-builtin-rules

PYTHON ?= $(shell command -v python3.11 2>/dev/null || command -v python3 2>/dev/null || echo python3.11)
VENV   := .venv
VPY    := $(VENV)/bin/python
VPIP   := $(VPY) -m pip --disable-pip-version-check
STAMPS := $(VENV)/.stamps
PIP_VERSION := 26.3
PYPI_PROBE  := https://pypi.org/simple/pip/

MSGS_PKG   := cable_transport_msgs
MSGS_BUILD := $(VENV)/.build/$(MSGS_PKG)
MSGS_SRCS  := $(MSGS_PKG)/CMakeLists.txt $(MSGS_PKG)/package.xml $(wildcard $(MSGS_PKG)/msg/*.msg)

PY_PKGS    := cable_transport cable_transport_ros sim_node controller_node teleop_node cable_transport_tools
PY_SETUP   := $(foreach p,$(PY_PKGS),$(p)/setup.py $(p)/setup.cfg $(p)/package.xml)

ROS_WS     := ros_ws
COLCON_STAMP := $(ROS_WS)/build/.colcon.stamp
# Everything colcon builds from (sources of the 7 packages), minus generated files.
COLCON_SRCS = $(shell find $(MSGS_PKG) $(PY_PKGS) -type f \
                -not -path '*/__pycache__/*' -not -path '*.egg-info*' -not -path '*/build/*' \
                -not -path '*/.pytest_cache/*' -not -path '*/.hypothesis/*' -not -name '*.pyc')
COLCON_EXES := sim_node/sim_node \
               controller_node/task_space_controller controller_node/tension_distributor \
               controller_node/anchor_reference controller_node/uav_controller \
               controller_node/controller_container controller_node/ground_controller \
               teleop_node/teleop_node teleop_node/teleop_keyboard teleop_node/joy_player \
               teleop_node/joy_reader teleop_node/plan_follower \
               cable_transport_tools/ct_record cable_transport_tools/ct_repair \
               cable_transport_tools/ct_report cable_transport_tools/ct_demo \
               cable_transport_tools/ct_plan \
               cable_transport_tools/ct_info cable_transport_tools/ct_play \
               cable_transport_tools/ct_regress cable_transport_tools/ct_export \
               cable_transport_tools/ct_foxglove

ABS_VENV := $(abspath $(VENV))
# Environment of every ROS process started from here (tests add a per-session domain id).
# Tests also turn on the generated messages' field type checks; demo and benchmarks run
# without them (they roughly double the cost of building an rclpy message).
RUN_ENV := AMENT_PREFIX_PATH="$${AMENT_PREFIX_PATH:-$(ABS_VENV)}" \
           ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
ROS_ENV := $(RUN_ENV) ROS_PYTHON_CHECK_FIELDS=1

.PHONY: all setup venv msgs install test pytest colcon colcon-check lint-docker demo bench multihost faults clean

all: setup

setup: venv msgs install

venv: $(STAMPS)/requirements
msgs: $(STAMPS)/msgs
install: $(STAMPS)/install

# ---------------------------------------------------------------------------- venv
$(STAMPS)/python:
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "error: $(PYTHON) not found: install Python 3.11 (or run make PYTHON=/path/to/python3.11)"; exit 1; }
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)' || { echo "error: $(PYTHON) is Python $$($(PYTHON) -c 'import platform; print(platform.python_version())'), the ros-jazzy-* wheels need Python 3.11"; exit 1; }
	@command -v cmake >/dev/null 2>&1 || { echo "error: cmake not found: apt-get install cmake (needed to build cable_transport_msgs)"; exit 1; }
	@command -v gcc >/dev/null 2>&1 || { echo "error: gcc not found: apt-get install build-essential (needed to build cable_transport_msgs)"; exit 1; }
	@command -v g++ >/dev/null 2>&1 || { echo "error: g++ not found: apt-get install build-essential (needed to build cable_transport_msgs)"; exit 1; }
	@[ -x $(VPY) ] || { echo "creating $(VENV) with $$(command -v $(PYTHON))"; $(PYTHON) -m venv $(VENV); }
	@$(VPY) -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)' || { echo "error: existing $(VENV) is not Python 3.11: make clean, then retry"; exit 1; }
	@mkdir -p $(STAMPS) && touch $@

$(STAMPS)/requirements: requirements.txt $(STAMPS)/python
	@$(VPY) -c 'import urllib.request; urllib.request.urlopen(urllib.request.Request("$(PYPI_PROBE)", method="HEAD"), timeout=20)' 2>/dev/null || { echo "error: PyPI ($(PYPI_PROBE)) is not reachable: the set-up installs its packages from there"; exit 1; }
	@echo "installing requirements.txt into $(VENV)"
	@$(VPIP) install -q pip==$(PIP_VERSION)
	@$(VPIP) install -q -r requirements.txt
	@touch $@

# ---------------------------------------------------------------------------- msgs
# Plain cmake into the venv prefix: `from cable_transport_msgs.msg import X` then works
# with nothing sourced (python module in site-packages, .so files in .venv/lib).
$(STAMPS)/msgs: $(MSGS_SRCS) $(STAMPS)/requirements
	@echo "building $(MSGS_PKG) into $(VENV)"
	@mkdir -p $(MSGS_BUILD)
	@cmake -S $(MSGS_PKG) -B $(MSGS_BUILD) -DCMAKE_PREFIX_PATH=$(ABS_VENV) \
	    -DCMAKE_INSTALL_PREFIX=$(ABS_VENV) -DPython3_EXECUTABLE=$(ABS_VENV)/bin/python \
	    -DBUILD_TESTING=OFF > $(MSGS_BUILD).configure.log 2>&1 || { cat $(MSGS_BUILD).configure.log; exit 1; }
	@cmake --build $(MSGS_BUILD) -j2 > $(MSGS_BUILD).build.log 2>&1 || { tail -50 $(MSGS_BUILD).build.log; exit 1; }
	@cmake --install $(MSGS_BUILD) > $(MSGS_BUILD).install.log 2>&1 || { tail -50 $(MSGS_BUILD).install.log; exit 1; }
	@cd /tmp && $(ABS_VENV)/bin/python -c 'from cable_transport_msgs.msg import SystemState' \
	    || { echo "error: cable_transport_msgs built but does not import from $(VENV)"; exit 1; }
	@touch $@

# ---------------------------------------------------------------------------- install
# Editable installs: later edits to the sources need no reinstall; only a change of
# setup.py/setup.cfg/package.xml (entry points, data files) does.
# editable_mode=compat puts each package root (e.g. ./sim_node) on sys.path through a
# .pth file. The default finder-based mode loses to the repository root whenever that
# is on sys.path (python -m ... from here): ./sim_node, a directory without __init__.py,
# is then imported as a namespace package and sim_node.sim_node is the wrong module.
$(STAMPS)/install: $(PY_SETUP) Makefile $(STAMPS)/requirements
	@echo "pip install -e $(PY_PKGS)"
	@mkdir -p $(VENV)/.build
	@$(VPIP) install -q --no-deps --no-build-isolation --config-settings editable_mode=compat \
	    $(foreach p,$(PY_PKGS),-e ./$(p)) > $(VENV)/.build/install.log 2>&1 \
	    || { cat $(VENV)/.build/install.log; exit 1; }
	@touch $@

# ---------------------------------------------------------------------------- test
test: setup
	$(ROS_ENV) $(VPY) -m pytest tests
	$(MAKE) --no-print-directory colcon-check
	$(MAKE) --no-print-directory lint-docker

PYTEST_ARGS ?= tests
pytest: setup
	$(ROS_ENV) $(VPY) -m pytest $(PYTEST_ARGS)

# ---------------------------------------------------------------------------- colcon
# The same build a real ROS install (and the Docker image) uses, here against the venv.
colcon: $(COLCON_STAMP)

$(COLCON_STAMP): $(COLCON_SRCS) $(STAMPS)/requirements
	@echo "colcon build of $(ROS_WS) (log: $(ROS_WS)/log)"
	@cd $(ROS_WS) && PATH="$(ABS_VENV)/bin:$$PATH" CMAKE_PREFIX_PATH=$(ABS_VENV) \
	    AMENT_PREFIX_PATH=$(ABS_VENV) $(ABS_VENV)/bin/colcon --log-base log build \
	    --merge-install --build-base build --install-base install \
	    --event-handlers console_cohesion- status- summary+ \
	    --cmake-args -DPython3_EXECUTABLE=$(ABS_VENV)/bin/python -DBUILD_TESTING=OFF \
	    > /dev/null 2>$(abspath $(ROS_WS))/colcon.stderr || { cat $(abspath $(ROS_WS))/colcon.stderr; \
	      tail -40 $(abspath $(ROS_WS))/log/latest_build/*/stdout_stderr.log 2>/dev/null; exit 1; }
	@rm -f $(ROS_WS)/colcon.stderr
	@touch $@

colcon-check: $(COLCON_STAMP)
	@for exe in $(COLCON_EXES); do \
	    [ -x $(ROS_WS)/install/lib/$$exe ] || { echo "error: colcon did not install $(ROS_WS)/install/lib/$$exe"; exit 1; }; \
	done
	@for p in $(MSGS_PKG) $(PY_PKGS); do \
	    [ -f $(ROS_WS)/install/share/ament_index/resource_index/packages/$$p ] || { echo "error: $$p missing from the ament index of $(ROS_WS)/install"; exit 1; }; \
	done
	@cd /tmp && PYTHONPATH=$(abspath $(ROS_WS))/install/lib/python3.11/site-packages \
	    AMENT_PREFIX_PATH=$(abspath $(ROS_WS))/install:$(ABS_VENV) \
	    LD_LIBRARY_PATH=$(abspath $(ROS_WS))/install/lib \
	    $(ABS_VENV)/bin/python -c 'import cable_transport_msgs.msg as m, sim_node, os; \
	        assert m.__file__.startswith("$(abspath $(ROS_WS))/install"), m.__file__; \
	        from cable_transport_msgs.msg import SystemState; SystemState()'
	@echo "colcon: $(ROS_WS)/install has the 7 packages and $(words $(COLCON_EXES)) executables under lib/<pkg>/"

# ---------------------------------------------------------------------------- lint
lint-docker: $(STAMPS)/requirements
	$(VENV)/bin/hadolint docker/Dockerfile
	@echo "hadolint: docker/Dockerfile OK"

# ---------------------------------------------------------------------------- run
demo: setup
	$(RUN_ENV) $(VENV)/bin/ct_demo $(DEMO_ARGS)

bench: setup
	@if [ -f bench/__main__.py ]; then $(RUN_ENV) $(VPY) -m bench $(BENCH_ARGS); \
	 elif [ -f bench/run_all.py ]; then $(RUN_ENV) $(VPY) bench/run_all.py $(BENCH_ARGS); \
	 else echo "error: no benchmarks yet (bench/__main__.py or bench/run_all.py)"; exit 1; fi

# The graph across hosts: ground station and 8 vehicles in network namespaces (needs root and
# iproute2), scenario B against one host, a 1 s link cut; prints the table and writes
# $(MULTIHOST_RESULTS). `make test` runs only the short multi-host cases.
MULTIHOST_RESULTS ?= bench/results/multihost.json
multihost: setup
	$(ROS_ENV) CT_MULTIHOST=1 CT_MULTIHOST_RESULTS=$(MULTIHOST_RESULTS) \
	    CT_MULTIHOST_RUNS_DIR=runs/multihost $(VPY) -m pytest tests/multihost $(MULTIHOST_ARGS)

# Fault injection through the graph (issue 14): every class, every trial (about an hour on the
# 2-core VM); prints the table and writes $(FAULTS_RESULTS). `make test` runs one short trial
# per class (tests/faults with CT_FAULTS unset).
FAULTS_RESULTS ?= bench/results/faults.json
faults: setup
	$(ROS_ENV) CT_FAULTS=full CT_FAULTS_RESULTS=$(FAULTS_RESULTS) $(VPY) -m pytest tests/faults $(FAULTS_ARGS)

clean:
	rm -rf $(VENV) $(ROS_WS)/build $(ROS_WS)/install $(ROS_WS)/log
	find . -name '*.egg-info' -prune -not -path './.git/*' -exec rm -rf {} +
