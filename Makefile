# pkm_dynamics developer/CI entry points. Everything lives in .venv (Python) and .ros_ws
# (colcon build of this package's interfaces, pkm_dynamics/msg|srv, generated from msg_schemas/);
# both are git-ignored. The library itself is an editable install in .venv; pkm_dynamics/__init__.py
# joins it with the generated pkm_dynamics.msg/.srv of .ros_ws (pkgutil.extend_path).
# Stamp files make a second run fast: they depend on the requirements files / msg sources.
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := test

PYTHON   ?= python3
VENV     := $(CURDIR)/.venv
ROS_WS   := $(CURDIR)/.ros_ws
VPY      := $(VENV)/bin/python
PIP      := $(VPY) -m pip --disable-pip-version-check
STAMPS   := $(VENV)/.stamps
PYTEST_ARGS ?=

export PKM_ROOT := $(CURDIR)
export PKM_VENV := $(VENV)
export PKM_ROS_WS := $(ROS_WS)
export PKM_DYNAMICS_CACHE ?= $(CURDIR)/.cache/models
# Source the ROS 2 environment (venv, ament index, interface install, LOCALHOST discovery).
ROSENV := set +u; . $(CURDIR)/tools/ros_env.sh; set -u;

MSG_SRCS := $(wildcard msg_schemas/msg/*.msg msg_schemas/srv/*.srv launch/*.py config/*.yaml config/*/*.yaml config/*/*.xml) \
  CMakeLists.txt package.xml pkm_dynamics/__init__.py
# pip installs only the versions CI tested (constraints.txt: `make constraints` regenerates it)
CONSTRAINTS := -c constraints.txt

.PHONY: venv bootstrap interfaces test test-all test-ros demo demo-lib bench soak clean distclean env constraints

venv bootstrap: $(STAMPS)/editable

$(STAMPS)/python: | $(VPY)
$(VPY):
	$(PYTHON) -m venv $(VENV)

$(STAMPS)/base: requirements.txt constraints.txt | $(VPY)
	@mkdir -p $(STAMPS)
	$(PIP) install -q $(CONSTRAINTS) -r requirements.txt
	@touch $@

$(STAMPS)/ros: requirements-ros.txt constraints.txt tools/fix_wheel_cmake.sh $(STAMPS)/base
	@mkdir -p $(STAMPS)
	$(PIP) install -q $(CONSTRAINTS) -r requirements-ros.txt
	bash tools/fix_wheel_cmake.sh $(VENV)
	@touch $@

# Build this package's interfaces with colcon: the same CMakeLists.txt a ROS workspace uses, with
# PKM_DYNAMICS_INTERFACES_ONLY (the library stays the editable install; .venv has COLCON_IGNORE).
# The source is reached through a symlink in $(ROS_WS)/src, as in a ROS workspace: with the
# repository itself as CMake source dir, the numpy include dir of .venv (inside it) that
# rosidl_generator_py exports is refused ("prefixed in the source directory").
$(ROS_WS)/.stamp-interfaces: $(MSG_SRCS) $(STAMPS)/ros
	@mkdir -p $(ROS_WS)/src && touch $(ROS_WS)/COLCON_IGNORE && ln -sfn $(CURDIR) $(ROS_WS)/src/pkm_dynamics
	@echo "colcon build pkm_dynamics interfaces -> $(ROS_WS)/install (output: $(ROS_WS)/colcon.log)"
	@$(ROSENV) cd $(CURDIR) && colcon --log-base $(ROS_WS)/log build \
	  --base-paths $(ROS_WS)/src --build-base $(ROS_WS)/build --install-base $(ROS_WS)/install \
	  --cmake-args -DPKM_DYNAMICS_INTERFACES_ONLY=ON -DBUILD_TESTING=OFF \
	  > $(ROS_WS)/colcon.log 2>&1 || { tail -40 $(ROS_WS)/colcon.log; exit 1; }
	$(ROSENV) $(VPY) -c "from pkm_dynamics.ros.interfaces import PlatformState, EvaluateInverseDynamics, RegenerateModel"
	@touch $@

interfaces: $(ROS_WS)/.stamp-interfaces

# Editable install of pkm_dynamics (console scripts in .venv/bin). The egg-link puts the
# repository on sys.path, which is what pkgutil.extend_path in pkm_dynamics/__init__.py needs.
$(STAMPS)/editable: setup.py package.xml $(ROS_WS)/.stamp-interfaces
	$(PIP) install -q --no-deps --no-build-isolation -e .
	@touch $@

env: venv
	@echo "run:  . tools/ros_env.sh"

# pytest exit 5 (no tests collected) is an error here, never a silent pass.
define run_pytest
	$(ROSENV) cd $(CURDIR) && rc=0; $(VPY) -m pytest $(1) $(PYTEST_ARGS) || rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "ERROR: pytest collected no tests" >&2; fi; exit $$rc
endef

test: venv
	$(call run_pytest,-m "not slow")

test-all: venv
	$(call run_pytest,)

test-ros: venv
	$(call run_pytest,-m "ros and not slow" test/ros)

demo: venv
	$(ROSENV) cd $(CURDIR) && if [ -f pkm_dynamics/ros/demo.py ]; then \
	  $(VPY) -m pkm_dynamics.ros.demo; else $(VPY) -m pkm_dynamics.cli.demo; fi

demo-lib: venv
	$(ROSENV) cd $(CURDIR) && $(VPY) -m pkm_dynamics.cli.demo

# Every benchmark except the 10-minute soak (make soak). Each one replaces its own section of
# docs/benchmarks.md (date, commit, machine and load included; bench/benchmarks_doc.py): core and
# c write their tables, the others their printed output. The README links there, never copies.
BENCH_DOC := docs/benchmarks.md
BENCH_SECTION := $(VPY) bench/benchmarks_doc.py --doc $(BENCH_DOC)
bench: venv
	$(ROSENV) cd $(CURDIR) && $(VPY) bench/bench_core.py --doc $(BENCH_DOC) && \
	  $(VPY) bench/bench_c.py --doc $(BENCH_DOC) && \
	  $(BENCH_SECTION) --section runtime --title "Python API per state (bench_runtime.py)" \
	    --command "python bench/bench_runtime.py" && \
	  $(BENCH_SECTION) --section node --title "ROS 2 node against a plain rclpy relay (bench_node.py)" \
	    --command "python bench/bench_node.py" && \
	  $(BENCH_SECTION) --section sweep --title "Design sweeps, serial and on a 2-worker Dask cluster (bench_sweep.py, sweep_scaling_probe.py)" \
	    --command "python bench/bench_sweep.py" --command "python bench/sweep_scaling_probe.py"

# The long run on a quiet machine: 10 minutes per phase (the node recording, not recording, the
# simulator), about 32 minutes in all; --strict: samples lost under CPU starvation count too.
# Ends with one PASS/FAIL summary line per phase; the exit status is 0 only if all pass.
soak: venv
	$(ROSENV) cd $(CURDIR) && $(VPY) bench/soak.py --minutes 10 --strict

# Regenerate constraints.txt from the working venv: the exact versions of everything
# requirements*.txt pull in (tools/make_constraints.py walks the dependency tree).
constraints: venv
	$(VPY) tools/make_constraints.py requirements.txt requirements-ros.txt > constraints.txt.new
	mv constraints.txt.new constraints.txt

clean:
	rm -rf $(ROS_WS) build install log .pytest_cache $(CURDIR)/.cache

distclean: clean
	rm -rf $(VENV) *.egg-info
