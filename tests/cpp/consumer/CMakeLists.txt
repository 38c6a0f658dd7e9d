# A downstream project: finds the installed core with find_package and links aofc::aofc; one
# aofc_generate line makes the library r50 (the R-50 design's C API and constant parameters).
cmake_minimum_required(VERSION 3.18)
project(aofc_consumer C CXX)
set(CMAKE_C_STANDARD 11)
find_package(aofc 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE aofc::aofc)

aofc_generate(r50 ${DESIGN})
add_executable(consumer_c consumer_c.c)
target_compile_options(consumer_c PRIVATE -Wall -Wextra -Werror)
target_link_libraries(consumer_c PRIVATE r50)
add_executable(consumer_generated generated.cpp)
target_link_libraries(consumer_generated PRIVATE r50)
