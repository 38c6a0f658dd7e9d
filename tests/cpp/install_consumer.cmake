# ctest -P script: install the core into a fresh prefix, then configure, build and run a consumer
# (DESIGN: the R-50 design file for its aofc_generate; PYTHON: one with aofc_rt installed).
set(prefix ${WORK}/install)
set(cbuild ${WORK}/consumer)
file(REMOVE_RECURSE ${prefix} ${cbuild})
foreach(cmd
    "${CMAKE_COMMAND};--install;${BUILD};--prefix;${prefix}"
    "${CMAKE_COMMAND};-S;${SOURCE}/tests/cpp/consumer;-B;${cbuild};-G;Ninja;-DCMAKE_PREFIX_PATH=${prefix};-DDESIGN=${DESIGN};-DAOFC_PYTHON=${PYTHON}"
    "${CMAKE_COMMAND};--build;${cbuild}"
    "${cbuild}/consumer"
    "${cbuild}/consumer_c"
    "${cbuild}/consumer_generated")
  execute_process(COMMAND ${cmd} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${cmd}")
  endif()
endforeach()
