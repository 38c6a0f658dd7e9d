# make demo | make test | make bench: each sets everything up first (Debian packages, .venv, build).
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
BUILD := build
DEB_PACKAGES := libeigen3-dev valgrind clang-14 libclang-rt-14-dev
SOURCES := $(shell find cpp python cmake -type f -not -name '*.pyc' -not -path '*/__pycache__/*') CMakeLists.txt pyproject.toml

.PHONY: setup demo test test-cpp test-sanitize test-python test-fuzz check-api bench fuzz clean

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

# Fuzzing: libFuzzer (clang, ASan + UBSan) on the C++ step, atheris on the Python module.
# make fuzz FUZZ_SECONDS=600 for a real campaign; make test runs each for FUZZ_TEST_SECONDS.
FUZZ_SECONDS ?= 300
FUZZ_TEST_SECONDS ?= 15
FUZZ_FLAGS := -std=c++17 -O1 -g -ffp-contract=off -fsanitize=fuzzer,address,undefined,float-divide-by-zero \
  -fno-sanitize-recover=all -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror
$(BUILD)/fuzz/fuzz_step: tests/fuzz/fuzz_step.cpp $(wildcard cpp/include/aofc/*.hpp) cpp/tools/design_file.hpp | $(BUILD)/.debian
	mkdir -p $(@D)
	clang++-14 $(FUZZ_FLAGS) -Icpp/include -Icpp/tools -isystem /usr/include/eigen3 $< -o $@

define run_fuzzers
	mkdir -p $(BUILD)/fuzz/corpus_step $(BUILD)/fuzz/corpus_python
	AOFC_FUZZ_DESIGN=$(BUILD)/fuzz/r50_200hz.design $(BUILD)/fuzz/fuzz_step -max_total_time=$(1) -print_final_stats=1 \
	  -artifact_prefix=$(BUILD)/fuzz/ $(BUILD)/fuzz/corpus_step 2>&1 | tee $(BUILD)/fuzz/step.log | grep -E "^stat::|ERROR|SUMMARY|Done"
	cd /tmp && $(CURDIR)/$(VPY) $(CURDIR)/tests/fuzz/fuzz_python.py -max_total_time=$(1) -print_final_stats=1 \
	  -artifact_prefix=$(CURDIR)/$(BUILD)/fuzz/ $(CURDIR)/$(BUILD)/fuzz/corpus_python 2>&1 | tee $(CURDIR)/$(BUILD)/fuzz/python.log \
	  | grep -E "^stat::|ERROR|Uncaught|Done"
	@echo "fuzz: executions (C++, Python):" $$(grep -h number_of_executed_units $(BUILD)/fuzz/step.log $(BUILD)/fuzz/python.log | awk '{print $$2}')
endef

fuzz: setup $(BUILD)/fuzz/fuzz_step $(BUILD)/fuzz/r50_200hz.design
	$(call run_fuzzers,$(FUZZ_SECONDS))

test-fuzz: setup $(BUILD)/fuzz/fuzz_step $(BUILD)/fuzz/r50_200hz.design
	$(call run_fuzzers,$(FUZZ_TEST_SECONDS))

test: setup test-cpp test-sanitize test-python test-fuzz check-api

clean:
	rm -rf $(BUILD) $(VENV)

# Step-latency benchmarks (bench/README.md): the C++ program (steady_clock, callgrind) and the
# Python one; writes bench/results.json, bench/results.md and the table in bench/README.md.
$(BUILD)/bench/build.ninja: CMakeLists.txt bench/CMakeLists.txt | $(VENV)/.deps $(BUILD)/.debian
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake -S . -B $(BUILD)/bench -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DAOFC_BUILD_BENCH=ON -DCMAKE_EXPORT_COMPILE_COMMANDS=ON

bench: setup $(BUILD)/bench/build.ninja
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake --build $(BUILD)/bench
	$(VPY) bench/run_bench.py --build $(BUILD)/bench
