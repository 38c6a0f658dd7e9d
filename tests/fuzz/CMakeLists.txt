# libFuzzer targets (make fuzz, make test-fuzz): clang only, ASan + UBSan, the strict warnings of
# every other target (aofc_warnings) and the core's own flags (aofc). -O1 -g whatever the build type,
# as libFuzzer recommends. The executables land in the build directory's top level.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "AOFC_BUILD_FUZZERS needs clang for libFuzzer (e.g. -DCMAKE_CXX_COMPILER=clang++-14), "
                      "not ${CMAKE_CXX_COMPILER_ID}")
endif()

set(AOFC_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined,float-divide-by-zero -fno-sanitize-recover=all)

function(aofc_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/cpp/tools)
  target_link_libraries(${name} PRIVATE aofc aofc_warnings)
  target_compile_options(${name} PRIVATE -O1 -g ${AOFC_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE ${AOFC_FUZZ_FLAGS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endfunction()

aofc_fuzzer(fuzz_step)
