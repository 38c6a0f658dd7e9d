# aofc_generate(NAME DESIGN_FILE [SCALAR double|float])
#
# Generates NAME.hpp, NAME.h and NAME.cpp from DESIGN_FILE (written by aofc_rt's
# Design.save_text) at configure time with python -m aofc_rt.export, and creates the static
# library target NAME: NAME.cpp (the C API), the generated headers on its include path, linked to
# aofc::aofc (which brings -ffp-contract=off). A flight project adds one line and links NAME:
#
#   find_package(aofc REQUIRED)
#   aofc_generate(r50 ${CMAKE_CURRENT_SOURCE_DIR}/r50.design)
#   target_link_libraries(flight PRIVATE r50)   # #include "r50.h" (C) or "r50.hpp" (C++)
#
# The Python: AOFC_PYTHON (a CMake or environment variable) if set, else the Python3 interpreter
# CMake finds; it must import aofc_rt. A changed design file reconfigures; unchanged generated
# text is not rewritten, so nothing rebuilds.
function(aofc_generate name design_file)
  cmake_parse_arguments(PARSE_ARGV 2 ARG "" "SCALAR" "")
  if(ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "aofc_generate(${name}): unknown arguments ${ARG_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT ARG_SCALAR)
    set(ARG_SCALAR double)
  endif()
  if(NOT ARG_SCALAR MATCHES "^(double|float)$")
    message(FATAL_ERROR "aofc_generate(${name}): SCALAR must be double or float, got ${ARG_SCALAR}")
  endif()
  if(NOT AOFC_PYTHON AND DEFINED ENV{AOFC_PYTHON})
    set(AOFC_PYTHON "$ENV{AOFC_PYTHON}")
  endif()
  if(NOT AOFC_PYTHON)
    find_package(Python3 COMPONENTS Interpreter QUIET)
    if(NOT Python3_Interpreter_FOUND)
      message(FATAL_ERROR "aofc_generate(${name}): no Python 3 found; set AOFC_PYTHON to one with aofc_rt installed")
    endif()
    set(AOFC_PYTHON "${Python3_EXECUTABLE}")
  endif()
  execute_process(COMMAND "${AOFC_PYTHON}" -c "import aofc_rt.export" RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    string(STRIP "${err}" err)
    message(FATAL_ERROR "aofc_generate(${name}): ${AOFC_PYTHON} cannot import aofc_rt (set AOFC_PYTHON to a "
                        "Python with aofc_rt installed): ${err}")
  endif()
  get_filename_component(design "${design_file}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
  set(out "${CMAKE_CURRENT_BINARY_DIR}/aofc_generated/${name}")
  execute_process(COMMAND "${AOFC_PYTHON}" -m aofc_rt.export "${design}" --name "${name}" --out "${out}"
                          --scalar "${ARG_SCALAR}"
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    string(STRIP "${err}" err)
    message(FATAL_ERROR "aofc_generate(${name}): ${err}")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${design}")
  add_library(${name} STATIC "${out}/${name}.cpp")
  target_include_directories(${name} PUBLIC "${out}")
  target_link_libraries(${name} PUBLIC aofc::aofc)
  target_compile_features(${name} PUBLIC cxx_std_17)
  # Nothing in NAME.cpp throws or needs RTTI: without them a C program links no exception runtime.
  target_compile_options(${name} PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-exceptions -fno-rtti>)
endfunction()
