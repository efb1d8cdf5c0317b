# pkm_dynamics developer/CI entry points. Everything lives in .venv (Python) and .ros_ws
# (colcon build of msg_schemas = pkm_dynamics_interfaces); both are git-ignored.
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

MSG_SRCS := $(wildcard msg_schemas/msg/*.msg msg_schemas/srv/*.srv) msg_schemas/CMakeLists.txt msg_schemas/package.xml

.PHONY: venv bootstrap interfaces test test-all test-ros demo demo-lib bench clean distclean env

venv bootstrap: $(STAMPS)/editable

$(STAMPS)/python: | $(VPY)
$(VPY):
	$(PYTHON) -m venv $(VENV)

$(STAMPS)/base: requirements.txt | $(VPY)
	@mkdir -p $(STAMPS)
	$(PIP) install -q -r requirements.txt
	@touch $@

$(STAMPS)/ros: requirements-ros.txt tools/fix_wheel_cmake.sh $(STAMPS)/base
	@mkdir -p $(STAMPS)
	$(PIP) install -q -r requirements-ros.txt
	bash tools/fix_wheel_cmake.sh $(VENV)
	@touch $@

# Build the interface package with colcon (only msg_schemas; the venv carries COLCON_IGNORE).
$(ROS_WS)/.stamp-interfaces: $(MSG_SRCS) $(STAMPS)/ros
	@mkdir -p $(ROS_WS)
	@echo "colcon build msg_schemas -> $(ROS_WS)/install (output: $(ROS_WS)/colcon.log)"
	@$(ROSENV) cd $(CURDIR) && colcon --log-base $(ROS_WS)/log build \
	  --base-paths msg_schemas --build-base $(ROS_WS)/build --install-base $(ROS_WS)/install \
	  > $(ROS_WS)/colcon.log 2>&1 || { tail -40 $(ROS_WS)/colcon.log; exit 1; }
	$(ROSENV) $(VPY) -c "from pkm_dynamics_interfaces.msg import PlatformState; from pkm_dynamics_interfaces.srv import EvaluateInverseDynamics, RegenerateModel"
	@touch $@

interfaces: $(ROS_WS)/.stamp-interfaces

# Editable install of pkm_dynamics; console scripts go to .venv/bin (setup.cfg sends them to
# lib/pkm_dynamics for ros2 run, DIST_EXTRA_CONFIG overrides that for the venv).
$(STAMPS)/editable: setup.py setup.cfg package.xml $(ROS_WS)/.stamp-interfaces
	@printf '[develop]\nscript_dir=%s/bin\n[install]\ninstall_scripts=%s/bin\n' $(VENV) $(VENV) > $(STAMPS)/dist_extra.cfg
	DIST_EXTRA_CONFIG=$(STAMPS)/dist_extra.cfg $(PIP) install -q --no-deps --no-build-isolation -e .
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
	  $(VPY) -m pkm_dynamics.ros.demo; else $(VPY) -m pkm_dynamics.demo; fi

demo-lib: venv
	$(ROSENV) cd $(CURDIR) && $(VPY) -m pkm_dynamics.demo

bench: venv
	$(ROSENV) cd $(CURDIR) && for f in bench/*.py; do echo "== $$f"; $(VPY) $$f; done

clean:
	rm -rf $(ROS_WS) build install log .pytest_cache $(CURDIR)/.cache

distclean: clean
	rm -rf $(VENV) *.egg-info
