# make demo | make test | make bench: each sets everything up first (Debian packages, .venv, build).
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
BUILD := build
DEB_PACKAGES := libeigen3-dev valgrind
SOURCES := $(shell find cpp python cmake -type f -not -name '*.pyc' -not -path '*/__pycache__/*') CMakeLists.txt pyproject.toml

.PHONY: setup demo test test-cpp test-sanitize test-python check-api bench fuzz clean

setup: $(VENV)/.installed

$(BUILD)/.debian:
	@missing=""; for p in $(DEB_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	fi
	@mkdir -p $(BUILD) && touch $@

$(VENV)/.deps: requirements-dev.txt
	test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q -r requirements-dev.txt
	touch $@

$(VENV)/.installed: $(SOURCES) $(VENV)/.deps $(BUILD)/.debian
	$(VPY) -m pip install -q --no-build-isolation --no-deps .
	touch $@

demo: setup
	cd /tmp && $(CURDIR)/$(VPY) -m aofc_rt.demo

$(BUILD)/cpp/build.ninja: CMakeLists.txt tests/cpp/CMakeLists.txt | $(VENV)/.deps $(BUILD)/.debian
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake -S . -B $(BUILD)/cpp -G Ninja -DAOFC_BUILD_TESTS=ON

# Test data written by NumPy/SciPy: the paper's design and the airframe for the soak.
$(BUILD)/%/r50_200hz.design: $(VENV)/.installed
	mkdir -p $(@D)
	$(VPY) -c "from aofc_rt import r50; r50.paper_design().save_text('$@'); r50.save_airframe_text('$(@D)/r50_200hz.airframe')"

test-cpp: $(BUILD)/cpp/build.ninja $(BUILD)/cpp/r50_200hz.design
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake --build $(BUILD)/cpp
	cd $(BUILD)/cpp && PATH=$(CURDIR)/$(VENV)/bin:$$PATH ctest --output-on-failure

$(BUILD)/asan/build.ninja: CMakeLists.txt tests/cpp/CMakeLists.txt | $(VENV)/.deps $(BUILD)/.debian
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake -S . -B $(BUILD)/asan -G Ninja -DAOFC_BUILD_TESTS=ON \
	  -DAOFC_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAOFC_SOAK_STEPS=1000000

test-sanitize: $(BUILD)/asan/build.ninja $(BUILD)/asan/r50_200hz.design
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake --build $(BUILD)/asan
	cd $(BUILD)/asan && PATH=$(CURDIR)/$(VENV)/bin:$$PATH ctest --output-on-failure

test-python: setup
	$(VPY) -m pytest

check-api: setup
	@if [ -f ../shared/contract/check_api.py ]; then cd /tmp && $(CURDIR)/$(VPY) $(CURDIR)/../shared/contract/check_api.py; \
	else echo "check-api: ../shared/contract/check_api.py not here, skipped"; fi

test: setup test-cpp test-sanitize test-python check-api

clean:
	rm -rf $(BUILD) $(VENV)
