cmake_minimum_required(VERSION 3.18...3.31)

# The version is written once, in pyproject.toml: scikit-build-core passes it in; a plain configure
# reads it from there.
if(DEFINED SKBUILD_PROJECT_VERSION)
  set(AOFC_VERSION ${SKBUILD_PROJECT_VERSION})
else()
  file(READ ${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml _aofc_pyproject)
  if(NOT _aofc_pyproject MATCHES "\nversion *= *\"([0-9]+(\\.[0-9]+)*)\"")
    message(FATAL_ERROR "pyproject.toml: no line version = \"X.Y.Z\" (the [project] version)")
  endif()
  set(AOFC_VERSION ${CMAKE_MATCH_1})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml)
endif()
project(aofc_rt VERSION ${AOFC_VERSION} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)  # -std=c++17: no implicit FMA contraction
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(AOFC_BUILD_TESTS "Build the C++ tests" OFF)
option(AOFC_BUILD_BENCH "Build the C++ benchmark" OFF)
# libFuzzer targets (tests/fuzz): needs clang (-DCMAKE_CXX_COMPILER=clang++-14); make fuzz uses build/fuzz.
option(AOFC_BUILD_FUZZERS "Build the libFuzzer targets (clang, ASan + UBSan)" OFF)
# Outside scikit-build: also build the _core module (into the build directory, not installed) and the
# test-only NumPy allocator tests/python/poison; Python from -DPython_EXECUTABLE (the venv's).
option(AOFC_PYTHON_MODULE "Build the _core Python module and the test-only poison allocator" OFF)
option(AOFC_SANITIZE "Build everything (C++ tests, _core) with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# Appended after the sanitizer flags, e.g. for atheris (make test-python-sanitize, clang):
# "-fno-sanitize=vptr,function;-fsanitize=fuzzer-no-link".
set(AOFC_SANITIZE_EXTRA "" CACHE STRING "More compile and link options after the AOFC_SANITIZE ones (a list)")

if(AOFC_SANITIZE)
  set(AOFC_SANITIZE_FLAGS -fsanitize=address,undefined,float-divide-by-zero -fno-sanitize-recover=all
      -fno-omit-frame-pointer ${AOFC_SANITIZE_EXTRA})
  add_compile_options(${AOFC_SANITIZE_FLAGS})
  add_link_options(${AOFC_SANITIZE_FLAGS})
endif()

# Source-based coverage (make coverage, clang 19: docs/coverage.md): line, branch and MC/DC counters
# in every target, the C++ tests and the Python modules alike. Atomic counters: the tests step
# controllers on several threads at once, and a lost increment would show a branch side as taken.
option(AOFC_COVERAGE "Build everything with clang's source-based coverage and MC/DC (clang >= 19)" OFF)
if(AOFC_COVERAGE)
  set(AOFC_COVERAGE_FLAGS -fprofile-instr-generate -fcoverage-mapping -fcoverage-mcdc -fprofile-update=atomic)
  add_compile_options(${AOFC_COVERAGE_FLAGS})
  add_link_options(${AOFC_COVERAGE_FLAGS})
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
include(GNUInstallDirs)
# Where an install puts the headers and the CMake package: the system's folders, or inside the wheel
# (aofc_rt/include, aofc_rt/cmake: python -m aofc_rt --include and --cmake-dir print them).
if(SKBUILD)
  set(AOFC_INSTALL_INCLUDEDIR aofc_rt/include)
  set(AOFC_INSTALL_CMAKEDIR aofc_rt/cmake)
else()
  set(AOFC_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR})
  set(AOFC_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/aofc)
endif()

# The header-only core. Bit-exactness with the NumPy reference needs the baseline ISA (no FMA),
# no fast-math and no contraction: consumers get -ffp-contract=off with it.
add_library(aofc INTERFACE)
add_library(aofc::aofc ALIAS aofc)
target_include_directories(aofc INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<INSTALL_INTERFACE:${AOFC_INSTALL_INCLUDEDIR}>)
target_link_libraries(aofc INTERFACE Eigen3::Eigen)
target_compile_features(aofc INTERFACE cxx_std_17)
target_compile_options(aofc INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off -fno-fast-math>)

# Warnings our own translation units must be free of.
add_library(aofc_warnings INTERFACE)
target_compile_options(aofc_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror>)

# The Python modules: aofc_rt._core (cpp/src), aofc_rt.studies._r50_loop (cpp/studies/r50, the
# R-50 closed loop of the studies) and aofc_rt.studies._linear_loop (cpp/studies/linear, the closed
# loop on sim.LinearPlant): the studies' are not part of the library, their headers not installed. As
# pybind11_add_module: each exports only its PyInit_, so its calls into the core are direct (not
# through the PLT) and its symbols cannot clash with another module's.
set(AOFC_BINDING_SOURCES cpp/src/conversion.cpp)
function(aofc_python_module name)
  python_add_library(${name} MODULE ${ARGN} ${AOFC_BINDING_SOURCES} WITH_SOABI)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src)
  target_link_libraries(${name} PRIVATE pybind11::headers aofc aofc_warnings)
  set_target_properties(${name} PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
endfunction()
macro(aofc_python_modules)
  aofc_python_module(_core cpp/src/module.cpp cpp/src/controller.cpp cpp/src/fast_path.cpp)
  aofc_python_module(_r50_loop cpp/studies/r50/r50_loop.cpp)
  target_include_directories(_r50_loop PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/studies/r50)
  aofc_python_module(_linear_loop cpp/studies/linear/linear_loop.cpp)
endmacro()

if(SKBUILD)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  aofc_python_modules()
  install(TARGETS _core DESTINATION aofc_rt)
  install(TARGETS _r50_loop _linear_loop DESTINATION aofc_rt/studies)
endif()
# The headers and the CMake package (find_package(aofc), aofc_generate), on the system or in the
# wheel, where aofc_rt.fmu also compiles an FMU against the headers at export time.
include(CMakePackageConfigHelpers)
install(DIRECTORY cpp/include/aofc DESTINATION ${AOFC_INSTALL_INCLUDEDIR})
install(TARGETS aofc EXPORT aofcTargets)
install(EXPORT aofcTargets NAMESPACE aofc:: DESTINATION ${AOFC_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/aofcConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/aofcConfig.cmake
  INSTALL_DESTINATION ${AOFC_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/aofcConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/aofcConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/aofcConfigVersion.cmake
  cmake/aofc_generate.cmake DESTINATION ${AOFC_INSTALL_CMAKEDIR})

if(AOFC_PYTHON_MODULE AND NOT SKBUILD)
  enable_language(C)
  find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
  if(NOT pybind11_DIR)
    execute_process(COMMAND ${Python_EXECUTABLE} -m pybind11 --cmakedir OUTPUT_VARIABLE _pybind11_dir
                    OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _pybind11_rc)
    if(_pybind11_rc EQUAL 0)
      set(pybind11_DIR ${_pybind11_dir} CACHE PATH "pybind11's CMake package (from ${Python_EXECUTABLE})")
    endif()
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  aofc_python_modules()
  add_subdirectory(tests/python/poison)
endif()

if(AOFC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
if(AOFC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(AOFC_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
