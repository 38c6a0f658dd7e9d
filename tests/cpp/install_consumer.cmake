# ctest -P script: install the core into a fresh prefix, then configure, build and run a consumer.
set(prefix ${WORK}/install)
set(cbuild ${WORK}/consumer)
file(REMOVE_RECURSE ${prefix} ${cbuild})
foreach(cmd
    "${CMAKE_COMMAND};--install;${BUILD};--prefix;${prefix}"
    "${CMAKE_COMMAND};-S;${SOURCE}/tests/cpp/consumer;-B;${cbuild};-G;Ninja;-DCMAKE_PREFIX_PATH=${prefix}"
    "${CMAKE_COMMAND};--build;${cbuild}"
    "${cbuild}/consumer")
  execute_process(COMMAND ${cmd} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${cmd}")
  endif()
endforeach()
