# C++ tests: strict warnings with -Werror; the design file comes from NumPy/SciPy (make test-cpp).
set(AOFC_TEST_DESIGN ${CMAKE_BINARY_DIR}/r50_200hz.design CACHE FILEPATH "Design file from aofc_rt.r50")

add_executable(test_controller test_controller.cpp)
target_include_directories(test_controller PRIVATE ${PROJECT_SOURCE_DIR}/cpp/tools)
target_link_libraries(test_controller PRIVATE aofc aofc_warnings)
add_test(NAME controller COMMAND test_controller ${AOFC_TEST_DESIGN})

add_executable(test_freestanding test_freestanding.cpp)
target_link_libraries(test_freestanding PRIVATE aofc aofc_warnings)
target_compile_options(test_freestanding PRIVATE -fno-exceptions -fno-rtti)
add_test(NAME freestanding COMMAND test_freestanding)
