# make demo: only what the demo needs (a C++ compiler, Eigen, a venv with NumPy, SciPy and the
# package). make test | make check | make bench: everything first (make deb: also valgrind,
# clang, llvm-19 for make coverage, cppcheck and clang-tidy; the dev tools in .venv). make lint:
# ruff, mypy, import-linter and the generated C API's static checks (docs/deviations.md).
# CONTRIBUTING.md: every target.
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
BUILD := build
# What building _core needs (cmake and ninja come from pip), and what the tests add to it.
BUILD_DEB_PACKAGES := g++ libeigen3-dev
# make lint's static checks of the generated C API (tests/lint/static_checks.sh): not in make demo.
LINT_DEB_PACKAGES := cppcheck clang-tidy-19
# make coverage: clang 19, its profile runtime, llvm-profdata-19 and llvm-cov-19 (docs/coverage.md).
COVERAGE_DEB_PACKAGES := clang-19 libclang-rt-19-dev llvm-19
DEB_PACKAGES := $(BUILD_DEB_PACKAGES) valgrind clang-14 libclang-rt-14-dev $(LINT_DEB_PACKAGES) $(COVERAGE_DEB_PACKAGES)
SOURCES := $(shell find cpp python cmake -type f -not -name '*.pyc' -not -path '*/__pycache__/*') CMakeLists.txt pyproject.toml

.PHONY: setup deb deb-build demo test check lint test-cpp test-sanitize test-python test-python-debug \
  test-python-sanitize test-fuzz fuzz-build check-api bench fuzz clean

setup: $(VENV)/.installed $(VENV)/.deps $(BUILD)/.debian

# $(call install_debian,PACKAGES,STAMP): the missing PACKAGES (and python3-dev, python3-venv for a Python
# without headers or ensurepip); make deb, deb-build check every time, the stamps let targets check once.
define install_debian
	@missing=""; for p in $(1); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	$(PYTHON) -c "import sysconfig, os, sys; sys.exit(not os.path.isfile(sysconfig.get_paths()['include'] + '/Python.h'))" \
	  || missing="$$missing python3-dev"; \
	$(PYTHON) -c "import ensurepip" 2>/dev/null || missing="$$missing python3-venv"; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	fi
	@mkdir -p $(BUILD) && touch $(2)
endef

deb:
	$(call install_debian,$(DEB_PACKAGES),$(BUILD)/.debian)
$(BUILD)/.debian:
	$(call install_debian,$(DEB_PACKAGES),$@)
deb-build:
	$(call install_debian,$(BUILD_DEB_PACKAGES),$(BUILD)/.debian-build)
$(BUILD)/.debian-build:
	$(call install_debian,$(BUILD_DEB_PACKAGES),$@)

# requirements.txt: the runtime dependencies and the build requirements of pyproject.toml (the
# package is built without isolation, against these), all make demo installs.
$(VENV)/.base: requirements.txt
	test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q -r requirements.txt
	touch $@

# requirements-dev.txt: requirements.txt and the test tools, ruff, mypy, import-linter, matplotlib.
$(VENV)/.deps: requirements-dev.txt requirements.txt | $(VENV)/.base
	$(VPY) -m pip install -q -r requirements-dev.txt
	touch $@

# Built once for make demo and make test alike: the dev tools are not build inputs.
$(VENV)/.installed: $(SOURCES) | $(VENV)/.base $(BUILD)/.debian-build
	$(VPY) -m pip install -q --no-build-isolation --no-deps .
	touch $@

demo: deb-build $(VENV)/.installed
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

# The sanitized build also holds the sanitized _core module and the (unsanitized) poison allocator.
$(BUILD)/asan/build.ninja: CMakeLists.txt tests/cpp/CMakeLists.txt tests/python/poison/CMakeLists.txt \
  | $(VENV)/.deps $(BUILD)/.debian
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake -S . -B $(BUILD)/asan -G Ninja -DAOFC_BUILD_TESTS=ON \
	  -DAOFC_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAOFC_SOAK_STEPS=1000000 \
	  -DAOFC_PYTHON_MODULE=ON -DPython_EXECUTABLE=$(CURDIR)/$(VPY) -Dpybind11_DIR="$$($(VPY) -m pybind11 --cmakedir)"

test-sanitize: $(BUILD)/asan/build.ninja $(BUILD)/asan/r50_200hz.design
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake --build $(BUILD)/asan
	cd $(BUILD)/asan && PATH=$(CURDIR)/$(VENV)/bin:$$PATH ctest --output-on-failure

# PYTEST_JOBS: pytest-xdist workers for the plain runs (make check, test-python); MEMCHECK_JOBS for
# the allocator and sanitizer runs below (each worker inherits their environment and preloads, and
# a sanitizer report reaches the log through the worker's inherited stderr).
PYTEST_JOBS ?= 2
MEMCHECK_JOBS ?= 2
test-python: setup
	$(VPY) -m pytest -n $(PYTEST_JOBS)

# ruff, mypy and import-linter, configured in pyproject.toml (mypy reads _core's types from
# python/aofc_rt/_core.pyi; lint-imports reads python/, the source tree, not the installed copy).
# Then MISRA C:2012 on the generated C API, cppcheck and clang-tidy-19 on its C++ and the core,
# zero findings (tests/lint/static_checks.sh, generating into build/lint; docs/deviations.md).
lint: $(VENV)/.deps $(VENV)/.installed $(BUILD)/.debian
	$(VPY) -m ruff check .
	$(VPY) -m mypy
	PYTHONPATH=$(CURDIR)/python $(VENV)/bin/lint-imports
	tests/lint/static_checks.sh $(CURDIR)/$(VPY) $(CURDIR)/$(BUILD)/lint

# The quick loop while working (under 2 minutes): the plain C++ tests in build/cpp less those labelled
# slow (the soak, valgrind), no sanitizers, then pytest less the tests marked slow.
check: setup $(BUILD)/cpp/build.ninja $(BUILD)/cpp/r50_200hz.design
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake --build $(BUILD)/cpp
	cd $(BUILD)/cpp && PATH=$(CURDIR)/$(VENV)/bin:$$PATH ctest --output-on-failure -LE slow
	$(VPY) -m pytest -m "not slow" -n $(PYTEST_JOBS)

# The pytest suite against the installed module under Python's debug allocator hooks, with NumPy's
# data allocator replaced by tests/python/poison (freed buffers filled with 0x41, no cache).
# MEMCHECK_PYTEST_ARGS: more pytest arguments for both (e.g. -k ..., -x); default: the whole suite.
POISON_DIR := $(CURDIR)/$(BUILD)/asan/poison
MEMCHECK_PYTEST_ARGS ?=
test-python-debug: setup $(BUILD)/asan/build.ninja
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake --build $(BUILD)/asan --target aofc_poison
	PYTHONMALLOC=debug AOFC_POISON=1 AOFC_POISON_PATH=$(POISON_DIR) AOFC_EXPECT_CORE=$(CURDIR)/$(VENV)/ \
	  $(VPY) -m pytest -n $(MEMCHECK_JOBS) $(MEMCHECK_PYTEST_ARGS)

# The pytest suite and the atheris target against _core built with ASan + UBSan, preloaded into the
# unsanitized interpreter, every Python object (PYTHONMALLOC=malloc) and NumPy buffer (the poison
# allocator) through ASan's malloc. pytest: gcc's build/asan with gcc's libasan. atheris: clang-14's
# build/asan-fuzz (also -fsanitize=fuzzer-no-link: native coverage) with atheris's asan_with_fuzzer.so
# (ASan + UBSan + libFuzzer in one runtime; with gcc's libasan preloaded its coverage stubs shadow
# libFuzzer's and atheris fuzzes blind; that runtime lacks the vptr/function UBSan handlers).
# Each runs from BUILD_DIR/pkg: aofc_rt there is python/aofc_rt/* (symlinks) + BUILD_DIR's _core, _r50_loop and
# _linear_loop (in studies/).
# pytest --capture=sys: with fd capture a report printed during a test dies with the process unseen.
# Any sanitizer report in the output fails the target, also one from a child process.
SAN_EXTRA_FUZZ := -fno-sanitize=vptr,function;-fsanitize=fuzzer-no-link
$(BUILD)/asan-fuzz/build.ninja: CMakeLists.txt tests/python/poison/CMakeLists.txt | $(VENV)/.deps $(BUILD)/.debian
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake -S . -B $(BUILD)/asan-fuzz -G Ninja -DCMAKE_C_COMPILER=clang-14 \
	  -DCMAKE_CXX_COMPILER=clang++-14 -DAOFC_SANITIZE=ON "-DAOFC_SANITIZE_EXTRA=$(SAN_EXTRA_FUZZ)" \
	  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAOFC_PYTHON_MODULE=ON -DPython_EXECUTABLE=$(CURDIR)/$(VPY) \
	  -Dpybind11_DIR="$$($(VPY) -m pybind11 --cmakedir)"

# $(call san_pkg,BUILD_DIR): BUILD_DIR/pkg/aofc_rt, rebuilt each run (files added or removed in python/).
define san_pkg
	rm -rf $(1)/pkg && mkdir -p $(1)/pkg/aofc_rt/studies
	for f in $(CURDIR)/python/aofc_rt/*; do case "$${f##*/}" in __pycache__|_core*|studies) ;; *) ln -s "$$f" $(1)/pkg/aofc_rt/;; esac; done
	for f in $(CURDIR)/python/aofc_rt/studies/*; do case "$${f##*/}" in __pycache__|*.so) ;; *) ln -s "$$f" $(1)/pkg/aofc_rt/studies/;; esac; done
	ln -s $(CURDIR)/$(1)/_core.*.so $(1)/pkg/aofc_rt/
	ln -s $(CURDIR)/$(1)/_r50_loop.*.so $(CURDIR)/$(1)/_linear_loop.*.so $(1)/pkg/aofc_rt/studies/
endef
SAN_REPORT := ERROR: AddressSanitizer|ERROR: LeakSanitizer|runtime error:|SUMMARY: (Address|UndefinedBehavior)Sanitizer
# $(call san_env,BUILD_DIR,ASAN_RUNTIME)
san_env = LD_PRELOAD=$(2) ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1:halt_on_error=1:abort_on_error=0 \
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 PYTHONMALLOC=malloc AOFC_POISON=1 AOFC_POISON_PATH=$(POISON_DIR) \
  AOFC_EXPECT_CORE=$(CURDIR)/$(1)/ AOFC_EXPECT_ASAN=1 PYTHONPATH=$(CURDIR)/$(1)/pkg
# libstdc++ too: ASan resolves its __cxa_throw interceptor at start-up, and python does not load it.
GCC_ASAN = $$(gcc -print-file-name=libasan.so):$$(gcc -print-file-name=libstdc++.so)
ATHERIS_ASAN = $$($(CURDIR)/$(VPY) -c "import atheris; print(atheris.path())")/asan_with_fuzzer.so

test-python-sanitize: $(BUILD)/asan/build.ninja $(BUILD)/asan-fuzz/build.ninja | $(VENV)/.deps
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake --build $(BUILD)/asan --target _core _r50_loop _linear_loop aofc_poison
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake --build $(BUILD)/asan-fuzz --target _core _r50_loop _linear_loop
	$(call san_pkg,$(BUILD)/asan)
	cd $(BUILD)/asan/pkg && $(call san_env,$(BUILD)/asan,$(GCC_ASAN)) $(CURDIR)/$(VPY) -m pytest \
	  -c $(CURDIR)/pyproject.toml --rootdir=$(CURDIR) --capture=sys -n $(MEMCHECK_JOBS) $(MEMCHECK_PYTEST_ARGS) $(CURDIR)/tests/python 2>&1 \
	  | tee $(CURDIR)/$(BUILD)/asan/pytest.log
	! grep -E "$(SAN_REPORT)" $(BUILD)/asan/pytest.log
	$(call san_pkg,$(BUILD)/asan-fuzz)
	mkdir -p $(BUILD)/asan-fuzz/fuzz/corpus_python
	cd $(BUILD)/asan-fuzz/pkg && $(call san_env,$(BUILD)/asan-fuzz,$(ATHERIS_ASAN)) $(CURDIR)/$(VPY) \
	  $(CURDIR)/tests/python/poison/run_poisoned.py $(CURDIR)/tests/fuzz/fuzz_python.py \
	  -max_total_time=$(FUZZ_TEST_SECONDS) -print_final_stats=1 -detect_leaks=0 -rss_limit_mb=8192 \
	  -artifact_prefix=$(CURDIR)/$(BUILD)/asan-fuzz/fuzz/ $(CURDIR)/$(BUILD)/asan-fuzz/fuzz/corpus_python 2>&1 \
	  | tee $(CURDIR)/$(BUILD)/asan-fuzz/fuzz/python.log | grep -E "^stat::|ERROR|Uncaught|Done|runtime error"
	! grep -E "$(SAN_REPORT)" $(BUILD)/asan-fuzz/fuzz/python.log

check-api: setup
	@if [ -f ../shared/contract/check_api.py ]; then cd /tmp && $(CURDIR)/$(VPY) $(CURDIR)/../shared/contract/check_api.py; \
	else echo "check-api: ../shared/contract/check_api.py not here, skipped"; fi

# Fuzzing: libFuzzer (clang, ASan + UBSan) on the C++ step, atheris on the Python module.
# make fuzz FUZZ_SECONDS=600 for a real campaign; make test runs each for FUZZ_TEST_SECONDS.
# fuzz_step is a CMake target (tests/fuzz/CMakeLists.txt, AOFC_BUILD_FUZZERS) in the clang-14 build
# directory build/fuzz, with the warning flags of every other target. Debug: Eigen's assertions on.
FUZZ_SECONDS ?= 300
FUZZ_TEST_SECONDS ?= 15
$(BUILD)/fuzz/build.ninja: CMakeLists.txt tests/fuzz/CMakeLists.txt | $(VENV)/.deps $(BUILD)/.debian
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake -S . -B $(BUILD)/fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 \
	  -DCMAKE_BUILD_TYPE=Debug -DAOFC_BUILD_FUZZERS=ON

fuzz-build: $(BUILD)/fuzz/build.ninja
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake --build $(BUILD)/fuzz --target fuzz_step

define run_fuzzers
	mkdir -p $(BUILD)/fuzz/corpus_step $(BUILD)/fuzz/corpus_python
	AOFC_FUZZ_DESIGN=$(BUILD)/fuzz/r50_200hz.design $(BUILD)/fuzz/fuzz_step -max_total_time=$(1) -print_final_stats=1 \
	  -artifact_prefix=$(BUILD)/fuzz/ $(BUILD)/fuzz/corpus_step 2>&1 | tee $(BUILD)/fuzz/step.log | grep -E "^stat::|ERROR|SUMMARY|Done"
	cd /tmp && $(CURDIR)/$(VPY) $(CURDIR)/tests/fuzz/fuzz_python.py -max_total_time=$(1) -print_final_stats=1 \
	  -artifact_prefix=$(CURDIR)/$(BUILD)/fuzz/ $(CURDIR)/$(BUILD)/fuzz/corpus_python 2>&1 | tee $(CURDIR)/$(BUILD)/fuzz/python.log \
	  | grep -E "^stat::|ERROR|Uncaught|Done"
	@echo "fuzz: executions (C++, Python):" $$(grep -h number_of_executed_units $(BUILD)/fuzz/step.log $(BUILD)/fuzz/python.log | awk '{print $$2}')
endef

fuzz: setup fuzz-build $(BUILD)/fuzz/r50_200hz.design
	$(call run_fuzzers,$(FUZZ_SECONDS))

test-fuzz: setup fuzz-build $(BUILD)/fuzz/r50_200hz.design
	$(call run_fuzzers,$(FUZZ_TEST_SECONDS))

# make coverage runs the pytest suite under the debug allocator hooks as test-python-debug does, on
# the coverage build of the same sources (clang 19 instead of gcc): make test runs it in its place.
test: deb setup lint test-cpp test-sanitize test-python coverage test-python-sanitize test-fuzz check-api cross examples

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

# The mutation catalogue (tests/mutants): each mutant applied in a scratch copy
# (/tmp/aofc_mutate), built, ctest -LE slow and pytest -m "not slow" -x; prints the score and the
# survivors, writes build/mutants/report.json. Not part of make test or CI (over an hour for the
# whole catalogue). MUTATE_ARGS: e.g. --only NAME ..., --check, --list, --jobs 2.
MUTATE_ARGS ?=
.PHONY: mutate
mutate: $(VENV)/.deps $(BUILD)/.debian
	$(VPY) tests/mutants/run.py $(MUTATE_ARGS)

# mutmut over the Python-only numerical code (tests/mutants/mutmut): design.py, sim.py,
# r50.py, studies/r50/cases.py in a scratch copy (/tmp/aofc_mutmut), each mutant against the tests
# that reach it in pytest -m "not slow"; prints the score, writes build/mutmut/results.json.
# mutmut is installed here only (not in requirements-dev.txt: make test and CI never need it).
# MUTMUT_ARGS: e.g. --only 'aofc_rt.sim.*', --resume NAME ..., --results, --jobs 2.
MUTMUT_VERSION := 3.8.1
MUTMUT_ARGS ?=
.PHONY: mutmut
mutmut: setup
	$(VPY) -m pip show mutmut 2>/dev/null | grep -qx "Version: $(MUTMUT_VERSION)" || $(VPY) -m pip install -q mutmut==$(MUTMUT_VERSION)
	$(VPY) tests/mutants/mutmut/run.py $(MUTMUT_ARGS)

# ---- cross targets (docs/deploy.md): the generated C API of the R-50 design on
# x86-64 (golden), aarch64 and armhf Linux (qemu-user), Cortex-M7 and M4F bare metal (qemu-system-arm),
# every output record compared bit for bit; then the footprint tables and the worst case per step
# over the stress streams (fails on a mismatch or an unmet goal: docs/deploy.md). The rules are in
# cross/cross.mk. make cross-deb: only its Debian packages.
CROSS_DEB_PACKAGES := gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib g++-aarch64-linux-gnu g++-arm-linux-gnueabihf \
  qemu-user qemu-system-arm
define install_debian_cross
	@missing=""; for p in $(CROSS_DEB_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	fi
	@mkdir -p $(BUILD) && touch $(BUILD)/.debian-cross
endef
.PHONY: cross cross-deb
cross-deb:
	$(install_debian_cross)
$(BUILD)/.debian-cross:
	$(install_debian_cross)
cross: setup $(BUILD)/.debian-cross
	$(MAKE) --no-print-directory -k -f cross/cross.mk -j2 VPY=$(CURDIR)/$(VPY)

# ---- examples/flight: the R-50 design's generated code (aofc_rt.export) in a C and
# a C++ flight program, built with the project's flags, run, their outputs compared, the C program's
# telemetry log decoded by aofc_rt.telemetry.
EX := $(BUILD)/examples
EX_CXXFLAGS := -std=c++17 -O2 -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror -ffp-contract=off \
  -fno-exceptions -fno-rtti -Icpp/include -isystem /usr/include/eigen3 -I$(EX)/gen
.PHONY: examples
$(EX)/gen/r50.h: $(VENV)/.installed
	mkdir -p $(EX)
	$(VPY) -c "from aofc_rt import r50; r50.paper_design().save_text('$(EX)/r50.design')"
	$(VPY) -m aofc_rt.export $(EX)/r50.design --name r50 --out $(EX)/gen
$(EX)/flight_c: examples/flight/flight.c $(EX)/gen/r50.h
	gcc -std=c11 -O2 -Wall -Wextra -Werror -I$(EX)/gen -c examples/flight/flight.c -o $(EX)/flight.o
	g++ $(EX_CXXFLAGS) -c $(EX)/gen/r50.cpp -o $(EX)/r50.o
	g++ $(EX)/flight.o $(EX)/r50.o -lm -o $@
$(EX)/flight_cpp: examples/flight/flight.cpp $(EX)/gen/r50.h
	g++ $(EX_CXXFLAGS) examples/flight/flight.cpp -o $@
examples: $(EX)/flight_c $(EX)/flight_cpp
	$(EX)/flight_c $(EX)/telemetry.bin | tee $(EX)/flight_c.txt
	$(EX)/flight_cpp | tee $(EX)/flight_cpp.txt
	cmp $(EX)/flight_c.txt $(EX)/flight_cpp.txt
	$(VPY) -c "from aofc_rt import telemetry; f = telemetry.decode(open('$(EX)/telemetry.bin', 'rb').read()); \
	  print(f'telemetry: {len(f)} frames, max |e| {abs(f[\"e\"]).max():.3g} rad, final ‖W‖ {f[\"W_norm\"][-1]:.6g}')"

# ---- make coverage (docs/coverage.md): line, branch and MC/DC coverage of the core's headers and
# the generated C API. clang-19's source-based coverage in build/coverage (optimised: the counters
# are placed before optimisation), then ctest (less the valgrind runs), the pytest suite under the
# debug allocator hooks and the poison allocator (as test-python-debug, against build/coverage's
# _core and _r50_loop), the generated C API replaying cross/traces.py's traces, merged by
# llvm-profdata-19, reported by llvm-cov-19: HTML in build/coverage/html, the figures in
# build/coverage/coverage.json, and tests/coverage/report.py --check docs/coverage.md (a figure
# below the page's fails). make coverage-update: the page's table rewritten from the measurement.
COV := $(BUILD)/coverage
COV_PROFILE := $(CURDIR)/$(COV)/prof/%p-%m.profraw
COV_IGNORE := ^/usr/|/pybind11/|/\.venv/|/tests/|/studies/|/cpp/src/|/cpp/tools/|/cross/
COV_LLVM_COV := llvm-cov-19
.PHONY: coverage coverage-run coverage-update
$(COV)/build.ninja: CMakeLists.txt tests/cpp/CMakeLists.txt tests/python/poison/CMakeLists.txt \
  | $(VENV)/.deps $(BUILD)/.debian
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake -S . -B $(COV) -G Ninja -DCMAKE_C_COMPILER=clang-19 \
	  -DCMAKE_CXX_COMPILER=clang++-19 -DAOFC_COVERAGE=ON -DAOFC_BUILD_TESTS=ON -DAOFC_PYTHON_MODULE=ON \
	  -DCMAKE_BUILD_TYPE=Release -DAOFC_SOAK_STEPS=1000000 -DPython_EXECUTABLE=$(CURDIR)/$(VPY) \
	  -Dpybind11_DIR="$$($(VPY) -m pybind11 --cmakedir)"

coverage-run: setup $(COV)/build.ninja $(COV)/r50_200hz.design
	PATH=$(CURDIR)/$(VENV)/bin:$$PATH cmake --build $(COV) -j2
	rm -rf $(COV)/prof $(COV)/html && mkdir -p $(COV)/prof
	cd $(COV) && LLVM_PROFILE_FILE=$(COV_PROFILE) PATH=$(CURDIR)/$(VENV)/bin:$$PATH ctest --output-on-failure -E '^memcheck_'
	$(call san_pkg,$(COV))
	cd $(COV)/pkg && LLVM_PROFILE_FILE=$(COV_PROFILE) PYTHONMALLOC=debug AOFC_POISON=1 AOFC_POISON_PATH=$(CURDIR)/$(COV)/poison \
	  AOFC_EXPECT_CORE=$(CURDIR)/$(COV)/ PYTHONPATH=$(CURDIR)/$(COV)/pkg $(CURDIR)/$(VPY) -m pytest \
	  -c $(CURDIR)/pyproject.toml --rootdir=$(CURDIR) -n $(MEMCHECK_JOBS) $(MEMCHECK_PYTEST_ARGS) $(CURDIR)/tests/python
	LLVM_PROFILE_FILE=$(COV_PROFILE) $(VPY) tests/coverage/replay_capi.py $(COV)/capi
	$(VPY) tests/coverage/callgraph.py --gen $(COV)/capi/gen/r50 --out $(COV)/paths.json
	llvm-profdata-19 merge -o $(COV)/coverage.profdata $(COV)/prof/*.profraw
	objs=$$(ls $(COV)/_core.*.so $(COV)/_r50_loop.*.so $(COV)/capi/bin/*/replay $(COV)/capi/bin/r50/flight \
	  $(COV)/capi/bin/r50c_novec/no_vector_laws; \
	  find $(COV)/tests/cpp -maxdepth 1 -type f -perm -u+x | sort); \
	  args="-instr-profile=$(COV)/coverage.profdata -ignore-filename-regex=$(COV_IGNORE) $$(printf -- '-object=%s ' $$objs)"; \
	  $(COV_LLVM_COV) export -format=text $$args > $(COV)/coverage.json && \
	  $(COV_LLVM_COV) show -format=html -show-branches=count -show-mcdc -show-line-counts-or-regions \
	    -output-dir=$(COV)/html $$args && \
	  $(COV_LLVM_COV) report -show-mcdc-summary $$args | tee $(COV)/report.txt

coverage: coverage-run
	$(VPY) tests/coverage/report.py $(COV)/coverage.json --paths $(COV)/paths.json \
	  --uncovered $(COV)/uncovered.txt --check docs/coverage.md --check docs/safety.md

coverage-update: coverage-run
	$(VPY) tests/coverage/report.py $(COV)/coverage.json --paths $(COV)/paths.json \
	  --uncovered $(COV)/uncovered.txt --update docs/coverage.md --update docs/safety.md
