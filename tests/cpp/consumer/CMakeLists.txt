# A downstream project: finds the installed core with find_package and links aofc::aofc.
cmake_minimum_required(VERSION 3.18)
project(aofc_consumer CXX)
find_package(aofc 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE aofc::aofc)
