# C++ tests: strict warnings with -Werror; design and airframe files come from NumPy/SciPy
# (make test-cpp writes them). AOFC_SANITIZE=ON (top level) builds everything under ASan + UBSan.
set(AOFC_TEST_DESIGN ${CMAKE_BINARY_DIR}/r50_200hz.design CACHE FILEPATH "Design file from aofc_rt.r50")
set(AOFC_TEST_AIRFRAME ${CMAKE_BINARY_DIR}/r50_200hz.airframe CACHE FILEPATH "Airframe file from aofc_rt.r50")
set(AOFC_SOAK_STEPS 10000000 CACHE STRING "Closed-loop steps of the soak test")

# Requirements (docs/requirements.toml): a test's labels REQ:ID name those it checks, appended to
# its other labels (slow, readers), set where the test is added; tests/python/test_requirements.py
# reads them from this file.
function(aofc_test name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/cpp/tools)
  target_link_libraries(${name} PRIVATE aofc aofc_warnings)
endfunction()

# The text readers of cpp/tools against aofc_rt's, first: seconds, and the first to see a reader's bug.
find_program(AOFC_PYTHON NAMES python3 python)
aofc_test(text_readers)
if(AOFC_PYTHON)
  add_test(NAME text_readers COMMAND ${AOFC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/text_reader_files.py
           $<TARGET_FILE:text_readers> ${CMAKE_BINARY_DIR}/text_readers)
  set_tests_properties(text_readers PROPERTIES LABELS readers)
  set_property(TEST text_readers APPEND PROPERTY LABELS REQ:CKPT-FILES)
endif()

aofc_test(test_controller)
add_test(NAME controller COMMAND test_controller ${AOFC_TEST_DESIGN})
set_property(TEST controller APPEND PROPERTY LABELS REQ:HEAP-0 REQ:GUARD-NOT-INITIALISED REQ:GUARD-BAD-Y-COM
             REQ:GUARD-BAD-Y REQ:GUARD-BAD-YBAR REQ:GUARD-FINITE-COMMAND REQ:GUARD-DESIGN-REFUSE
             REQ:GUARD-RECOVERED REQ:CKPT-ROUNDTRIP REQ:CKPT-REFUSE REQ:CKPT-MISMATCH REQ:CKPT-COUNT-RESET)

# N channels in one object: the bits of N independent controllers, per-channel guards and restore.
aofc_test(test_multi_controller)
add_test(NAME multi_controller COMMAND test_multi_controller ${AOFC_TEST_DESIGN})

# cpp/studies/r50 (not installed): the R-50 plant and closed loop of aofc_rt.studies._r50_loop.
aofc_test(test_freestanding)
target_compile_options(test_freestanding PRIVATE -fno-exceptions -fno-rtti)
target_include_directories(test_freestanding PRIVATE ${PROJECT_SOURCE_DIR}/cpp/studies/r50)
add_test(NAME freestanding COMMAND test_freestanding)
set_property(TEST freestanding APPEND PROPERTY LABELS REQ:NOEXCEPT)

aofc_test(test_sim)
target_include_directories(test_sim PRIVATE ${PROJECT_SOURCE_DIR}/cpp/studies/r50)
add_test(NAME sim COMMAND test_sim ${AOFC_TEST_DESIGN} ${AOFC_TEST_AIRFRAME})
set_property(TEST sim APPEND PROPERTY LABELS REQ:HEAP-0)

aofc_test(soak)
add_test(NAME soak COMMAND soak ${AOFC_TEST_DESIGN} ${AOFC_TEST_AIRFRAME} ${AOFC_SOAK_STEPS})
# Label slow: the soak and the valgrind runs; make check runs ctest -LE slow (the quick loop).
set_tests_properties(soak PROPERTIES LABELS slow)
set_property(TEST soak APPEND PROPERTY LABELS REQ:HEAP-0 REQ:GUARD-FINITE-COMMAND REQ:GUARD-W-PROJECTED
             REQ:GUARD-V-PROJECTED)

# valgrind memcheck on the plain build: any error fails the run.
find_program(VALGRIND valgrind)
if(VALGRIND AND NOT AOFC_SANITIZE)
  # nouserintercepts: our counting operator new stays ours and allocates through the checked malloc.
  set(vg ${VALGRIND} --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite,indirect --quiet
         --soname-synonyms=somalloc=nouserintercepts)
  add_test(NAME memcheck_controller COMMAND ${vg} $<TARGET_FILE:test_controller> ${AOFC_TEST_DESIGN})
  add_test(NAME memcheck_freestanding COMMAND ${vg} $<TARGET_FILE:test_freestanding>)
  add_test(NAME memcheck_soak COMMAND ${vg} $<TARGET_FILE:soak> ${AOFC_TEST_DESIGN} ${AOFC_TEST_AIRFRAME} 200000)
  set_tests_properties(memcheck_controller memcheck_freestanding memcheck_soak PROPERTIES LABELS slow)
endif()

# Tests driven by NumPy/SciPy (the venv's python, first on PATH when make configures):
# each block on its own against aofc_rt.reference, and checkpoints through files both ways.
find_program(AOFC_PYTHON NAMES python3 python)

# install(EXPORT ... NAMESPACE aofc::) works for a downstream find_package(aofc), and its
# aofc_generate makes the R-50 design's C API a library the consumer's C and C++ programs link.
add_test(NAME install_consumer COMMAND ${CMAKE_COMMAND} -DSOURCE=${PROJECT_SOURCE_DIR} -DBUILD=${CMAKE_BINARY_DIR}
         -DWORK=${CMAKE_BINARY_DIR}/install_test -DDESIGN=${AOFC_TEST_DESIGN} -DPYTHON=${AOFC_PYTHON}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
aofc_test(test_blocks)
aofc_test(checkpoint_replay)
aofc_test(test_exp)
if(AOFC_PYTHON)
  add_test(NAME blocks COMMAND ${AOFC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/block_data.py
           $<TARGET_FILE:test_blocks> ${CMAKE_BINARY_DIR}/blocks)
  set_property(TEST blocks APPEND PROPERTY LABELS REQ:BITEXACT-REF REQ:EQ-13 REQ:EQ-24 REQ:EQ-27 REQ:EQ-33
               REQ:EQ-36 REQ:EQ-38 REQ:EQ-39 REQ:EQ-49 REQ:EQ-50 REQ:EQ-51 REQ:EQ-66 REQ:EQ-79)
  add_test(NAME checkpoint_files COMMAND ${AOFC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_files.py
           $<TARGET_FILE:checkpoint_replay> ${CMAKE_BINARY_DIR}/checkpoint_files)
  set_property(TEST checkpoint_files APPEND PROPERTY LABELS REQ:CKPT-FILES REQ:CKPT-ROUNDTRIP)
  add_test(NAME exp COMMAND ${AOFC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/exp_data.py
           $<TARGET_FILE:test_exp> ${CMAKE_BINARY_DIR}/exp)
  set_property(TEST exp APPEND PROPERTY LABELS REQ:BITEXACT-EXP REQ:EQ-79)
endif()

# The scalar path a Cortex-M flies, on this host: the bit-exact core tests again with the vector
# lanes off (-DAOFC_LANES=0), against the same reference data. Plain build only (the sanitized one
# tests the lanes' path).
if(NOT AOFC_SANITIZE)
  foreach(t test_controller test_blocks test_exp)
    add_executable(${t}_scalar ${t}.cpp)
    target_include_directories(${t}_scalar PRIVATE ${PROJECT_SOURCE_DIR}/cpp/tools)
    target_link_libraries(${t}_scalar PRIVATE aofc aofc_warnings)
    target_compile_definitions(${t}_scalar PRIVATE AOFC_LANES=0)
  endforeach()
  add_test(NAME controller_scalar COMMAND test_controller_scalar ${AOFC_TEST_DESIGN})
  set_property(TEST controller_scalar APPEND PROPERTY LABELS REQ:BITEXACT-LANES)
  if(AOFC_PYTHON)
    add_test(NAME blocks_scalar COMMAND ${AOFC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/block_data.py
             $<TARGET_FILE:test_blocks_scalar> ${CMAKE_BINARY_DIR}/blocks_scalar)
    set_property(TEST blocks_scalar APPEND PROPERTY LABELS REQ:BITEXACT-LANES REQ:BITEXACT-REF)
    add_test(NAME exp_scalar COMMAND ${AOFC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/exp_data.py
             $<TARGET_FILE:test_exp_scalar> ${CMAKE_BINARY_DIR}/exp_scalar)
    set_property(TEST exp_scalar APPEND PROPERTY LABELS REQ:BITEXACT-LANES REQ:BITEXACT-EXP)
  endif()
endif()
