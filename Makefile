# omnid: set-up, build and tests in two commands (`make demo`, `make test`).
# Everything lands in .ws/ (ignored): the catkin workspace, the venvs, the stamps.
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

ROOT    := $(abspath .)
WS      := $(ROOT)/.ws
ROS_PY  := /usr/bin/python3
VENV    := $(WS)/venv
VPY     := $(VENV)/bin/python
PY38ENV := $(WS)/py38
NOETIC  := /opt/ros/noetic
SUDO    := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
# A Python 3.8 for the Noetic-versions test run: Ubuntu 20.04's own, or one under pyenv.
PY38    ?= $(shell for p in $${PYENV_ROOT:-$$HOME/.pyenv}/versions/3.8*/bin/python3.8 /usr/bin/python3.8; do \
             [ -x $$p ] && $$p -c 'import sys; assert sys.version_info[:2] == (3, 8)' 2>/dev/null && { echo $$p; break; }; done)
# The ROS environment every build and ROS test step runs in.
ROSENV  := if [ -f $(NOETIC)/setup.bash ]; then set +u; . $(NOETIC)/setup.bash; set -u; fi; \
           export ROS_PYTHON_VERSION=3 PATH=/usr/bin:$$PATH;
DEVEL   := $(ROSENV) set +u; . $(WS)/devel/setup.bash; set -u;

.PHONY: help deps build demo test test-fast lint bench clean rviz-shot fixtures ws-src
help:
	@echo "make demo   install what is missing, build, run the simulated team through ROS, summarise"
	@echo "make test   install what is missing, build, run the whole suite"
	@echo "make bench  the benchmarks (p50/p99 on this machine)"

# --- set-up -----------------------------------------------------------------------------------
$(WS)/.apt: deps/debian-packages.txt
	@mkdir -p $(WS)
	@if [ -d $(NOETIC) ]; then \
	  echo "ROS Noetic found in $(NOETIC): rosdep installs package.xml's dependencies"; \
	  $(ROSENV) rosdep install --from-paths $(ROOT) --ignore-src -y; \
	else \
	  missing=$$(grep -v '^\s*#' deps/debian-packages.txt | xargs -n1 | while read p; do \
	    dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || echo $$p; done); \
	  if [ -n "$$missing" ]; then \
	    echo "installing Debian packages:" $$missing; \
	    $(SUDO) apt-get update -qq; \
	    DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	  fi; \
	fi
	@touch $@

$(WS)/.venv: $(WS)/.apt deps/requirements.txt
	@[ -x $(VPY) ] || $(ROS_PY) -m venv --system-site-packages $(VENV)
	@$(VPY) -m pip install -q --disable-pip-version-check -r deps/requirements.txt
	@touch $@

$(WS)/.py38: deps/requirements-py38.txt
	@if [ -z "$(PY38)" ]; then echo "no Python 3.8 found (python3.8 or pyenv): cannot run the Noetic-versions tests"; exit 1; fi
	@[ -x $(PY38ENV)/bin/python ] || $(PY38) -m venv $(PY38ENV)
	@$(PY38ENV)/bin/python -m pip install -q --disable-pip-version-check -r deps/requirements-py38.txt
	@touch $@

deps: $(WS)/.apt $(WS)/.venv

# --- build ------------------------------------------------------------------------------------
# the package in the workspace: a link to each top-level entry of the repository, not one link to
# the repository itself (it holds .ws: a loop that rosrun's find walked, offering 9 delta_nodes)
ws-src:
	@mkdir -p $(WS)/src
	@if [ -L $(WS)/src/omnid ]; then rm $(WS)/src/omnid; fi
	@mkdir -p $(WS)/src/omnid
	@for f in $(ROOT)/*; do ln -sfn "$$f" "$(WS)/src/omnid/$$(basename "$$f")"; done
	@find $(WS)/src/omnid -maxdepth 1 -xtype l -delete
	@touch $(WS)/CATKIN_IGNORE  # (rosdep and catkin_pkg from the repository: not this copy)

build: deps ws-src
	@# cfg/*.cfg build the reconfigure servers from the gains table: a changed table rebuilds them
	@for c in cfg/*.cfg; do [ $$c -nt src/omnid/control/gains.py ] || touch $$c; done
	@$(ROSENV) catkin_make -C $(WS) -DPYTHON_EXECUTABLE=$(ROS_PY) -DCATKIN_ENABLE_TESTING=ON \
	  --cmake-args -Wno-dev > $(WS)/build.log 2>&1 || { tail -n 40 $(WS)/build.log; exit 1; }
	@echo "built $(WS) (log: .ws/build.log)"

# --- run --------------------------------------------------------------------------------------
fixtures: build  ## re-record the replay fixtures (test/data/*.bag) with rosbag record
	@$(DEVEL) cd $(ROOT) && $(VPY) -m omnid.nodes.fixtures test/data

demo: build
	@$(DEVEL) $(ROS_PY) -m omnid params
	@echo
	@echo "Three simulated Omnids float the paper's 15.6 kg PVC assembly through ROS (roscore,"
	@echo "team_sim.launch, a scripted push, rosbag record), then the session's summary:"
	@$(DEVEL) cd $(ROOT) && $(VPY) -m omnid demo --bag $(WS)/demo.bag

# rviz, Xvfb and ImageMagick for the screenshot, the hog test and benchmark (rviz drawing the
# team under the load) and the screenshot's test: not needed by demo, nor by a robot's PC
$(WS)/.rviz: $(WS)/.apt
	@missing=""; for p in rviz xvfb xauth imagemagick; do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || missing="$$missing $$p"; done; \
	  if [ -n "$$missing" ]; then $(SUDO) apt-get update -qq; DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; fi
	@touch $@

rviz-shot: build $(WS)/.rviz
	@$(DEVEL) cd $(ROOT) && $(VPY) -m omnid demo --rviz-shot $(WS)/rviz.png

bench: build $(WS)/.rviz
	@$(DEVEL) cd $(ROOT) && $(VPY) -m omnid bench
	@echo "== firmware/: the decoder's cycles per frame on an emulated Cortex-M4 (unicorn)"
	@$(MAKE) --no-print-directory -C firmware cycles PYTHON=$(VPY)

# --- tests ------------------------------------------------------------------------------------
lint: build
	@echo "== catkin_lint"
	@$(ROSENV) catkin_lint -W2 --strict --explain $(WS)/src/omnid
	@echo "== vermin (Python 3.8 syntax and library use)"
	@$(VENV)/bin/vermin --no-tips --violations --eval-annotations -t=3.8- src nodes scripts test setup.py
	@echo "== ruff (pyflakes, syntax, import order: ruff.toml)"
	@cd $(ROOT) && $(VENV)/bin/ruff check --no-cache src nodes scripts test setup.py
	@echo "== mypy (the pure core's annotations: mypy.ini)"
	@cd $(ROOT) && $(VENV)/bin/mypy --config-file mypy.ini --cache-dir=/dev/null

test-fast: deps
	@echo "== ROS-free tests, ROS Python ($$($(VPY) --version))"
	@cd $(ROOT) && $(VPY) -m pytest -q -p no:cacheprovider test --ignore=test/ros

test: build lint $(WS)/.py38 $(WS)/.rviz
	@# the demo first, on a rested machine: the whole simulated team in real time takes about 1.5 of
	@# this machine's 2 cores, and after minutes of the suites a shared VM's CPU runs slower
	@echo "== make demo's run and its claims (test/ros/test_demo.py)"
	@$(DEVEL) cd $(ROOT) && $(VPY) -m pytest -q -p no:cacheprovider test/ros/test_demo.py
	@echo "== firmware/: the C library's unit tests and fuzz (ASan+UBSan), the Cortex-M4 build and its size"
	@$(MAKE) --no-print-directory -C firmware test cross
	@echo "== ROS-free tests, ROS Python ($$($(VPY) --version))"
	@cd $(ROOT) && $(VPY) -m pytest -q -p no:cacheprovider test --ignore=test/ros
	@echo "== ROS-free tests, Noetic's versions (Python 3.8, numpy 1.17, rosbags 0.9.23)"
	@cd $(ROOT) && $(PY38ENV)/bin/python -m pytest -q -p no:cacheprovider test --ignore=test/ros -m "not ros_python and not readme and not firmware"
	@echo "== node tests against a real ROS master"
	@$(DEVEL) cd $(ROOT) && $(VPY) -m pytest -q -p no:cacheprovider test/ros --ignore=test/ros/test_demo.py
	@echo "== rostest and launch-file checks (catkin run_tests)"
	@rm -rf $(WS)/build/test_results
	@# -j1: each rostest brings up a whole simulated team; two at once starve a two-core machine
	@$(DEVEL) catkin_make -C $(WS) run_tests -j1 > $(WS)/run_tests.log 2>&1 || { tail -n 60 $(WS)/run_tests.log; exit 1; }
	@# on a failure the results come last, so the end of CI's output names the failing test
	@$(DEVEL) catkin_test_results $(WS)/build/test_results > /dev/null 2>&1 || { tail -n 60 $(WS)/run_tests.log; $(DEVEL) catkin_test_results --verbose $(WS)/build/test_results 2>&1 | tail -n 80; exit 1; }
	@echo "all tests passed"

clean:
	rm -rf $(WS)
