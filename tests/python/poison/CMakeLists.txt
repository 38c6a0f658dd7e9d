# Test-only NumPy data allocator that poisons freed buffers (aofc_poison.c). Built without the
# sanitizer flags of the parent directory, so the one .so loads both in a plain interpreter
# (make test-python-debug) and next to a preloaded ASan runtime (make test-python-sanitize).
set_property(DIRECTORY PROPERTY COMPILE_OPTIONS "")
set_property(DIRECTORY PROPERTY LINK_OPTIONS "")

Python_add_library(aofc_poison MODULE aofc_poison.c WITH_SOABI)
target_link_libraries(aofc_poison PRIVATE Python::NumPy)
set_target_properties(aofc_poison PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/poison)
target_compile_options(aofc_poison PRIVATE
  $<$<C_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror>)
