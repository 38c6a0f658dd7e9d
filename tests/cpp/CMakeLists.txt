# C++ tests: strict warnings with -Werror; design and airframe files come from NumPy/SciPy
# (make test-cpp writes them). AOFC_SANITIZE=ON (top level) builds everything under ASan + UBSan.
set(AOFC_TEST_DESIGN ${CMAKE_BINARY_DIR}/r50_200hz.design CACHE FILEPATH "Design file from aofc_rt.r50")
set(AOFC_TEST_AIRFRAME ${CMAKE_BINARY_DIR}/r50_200hz.airframe CACHE FILEPATH "Airframe file from aofc_rt.r50")
set(AOFC_SOAK_STEPS 10000000 CACHE STRING "Closed-loop steps of the soak test")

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
endif()

aofc_test(test_controller)
add_test(NAME controller COMMAND test_controller ${AOFC_TEST_DESIGN})

# cpp/studies/r50 (not installed): the R-50 plant and closed loop of aofc_rt.studies._r50_loop.
aofc_test(test_freestanding)
target_compile_options(test_freestanding PRIVATE -fno-exceptions -fno-rtti)
target_include_directories(test_freestanding PRIVATE ${PROJECT_SOURCE_DIR}/cpp/studies/r50)
add_test(NAME freestanding COMMAND test_freestanding)

aofc_test(test_sim)
target_include_directories(test_sim PRIVATE ${PROJECT_SOURCE_DIR}/cpp/studies/r50)
add_test(NAME sim COMMAND test_sim ${AOFC_TEST_DESIGN} ${AOFC_TEST_AIRFRAME})

aofc_test(soak)
add_test(NAME soak COMMAND soak ${AOFC_TEST_DESIGN} ${AOFC_TEST_AIRFRAME} ${AOFC_SOAK_STEPS})
# Label slow: the soak and the valgrind runs; make check runs ctest -LE slow (the quick loop).
set_tests_properties(soak PROPERTIES LABELS slow)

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
  add_test(NAME checkpoint_files COMMAND ${AOFC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_files.py
           $<TARGET_FILE:checkpoint_replay> ${CMAKE_BINARY_DIR}/checkpoint_files)
  add_test(NAME exp COMMAND ${AOFC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/exp_data.py
           $<TARGET_FILE:test_exp> ${CMAKE_BINARY_DIR}/exp)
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
  if(AOFC_PYTHON)
    add_test(NAME blocks_scalar COMMAND ${AOFC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/block_data.py
             $<TARGET_FILE:test_blocks_scalar> ${CMAKE_BINARY_DIR}/blocks_scalar)
    add_test(NAME exp_scalar COMMAND ${AOFC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/exp_data.py
             $<TARGET_FILE:test_exp_scalar> ${CMAKE_BINARY_DIR}/exp_scalar)
  endif()
endif()
