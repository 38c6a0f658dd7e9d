# Step-latency benchmark (make bench): the core linked as a consumer links it, strict warnings with
# -Werror, the default (baseline) ISA. cpp/tools gives design_file.hpp, tests/cpp alloc_hook.hpp.
add_executable(bench_step bench_step.cpp)
target_include_directories(bench_step PRIVATE ${PROJECT_SOURCE_DIR}/cpp/tools ${PROJECT_SOURCE_DIR}/tests/cpp)
target_link_libraries(bench_step PRIVATE aofc aofc_warnings)
# -g for the line-level callgrind profile in results.json; it does not change the generated code.
target_compile_options(bench_step PRIVATE -g)
# The same program with the three-channel mode (count3): a separate binary, so that bench_step's
# single-channel code is compiled as a one-channel user's is.
add_executable(bench_multi bench_step.cpp)
target_compile_definitions(bench_multi PRIVATE AOFC_BENCH_MULTI=1)
target_include_directories(bench_multi PRIVATE ${PROJECT_SOURCE_DIR}/cpp/tools ${PROJECT_SOURCE_DIR}/tests/cpp)
target_link_libraries(bench_multi PRIVATE aofc aofc_warnings)
