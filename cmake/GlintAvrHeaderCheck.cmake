# ctest script: every public core header must compile with avr-g++ (the
# firmware compiler, avr-g++ 5.4, C++14) on its own.
#
#   cmake -DAVR_CXX=<avr-g++ or empty> -DINCLUDE_DIR=<core/include>
#         -DWORK_DIR=<scratch dir> -P GlintAvrHeaderCheck.cmake
#
# Prints "SKIPPED: ..." (the test's SKIP_REGULAR_EXPRESSION) when avr-g++ is
# absent. The header list is globbed when the test runs, so new headers are
# checked without re-running cmake.
cmake_minimum_required(VERSION 3.25)

if(NOT AVR_CXX OR NOT EXISTS "${AVR_CXX}")
  message("SKIPPED: avr-g++ not found (install gcc-avr and avr-libc, e.g. `make deps`)")
  return()
endif()

file(GLOB _headers RELATIVE "${INCLUDE_DIR}" "${INCLUDE_DIR}/glint/*.hpp")
list(SORT _headers)
if(NOT _headers)
  message(FATAL_ERROR "no headers in ${INCLUDE_DIR}/glint/")
endif()

set(_flags -std=c++14 -Os -mmcu=atmega88 -fno-exceptions -fno-rtti
           -Wall -Wextra -Werror -fsyntax-only)
file(MAKE_DIRECTORY "${WORK_DIR}")
set(_failed "")
foreach(_h IN LISTS _headers)
  # Compile a one-line .cpp that includes the header: compiling the header
  # itself would warn "#pragma once in main file".
  string(MAKE_C_IDENTIFIER "${_h}" _id)
  set(_src "${WORK_DIR}/${_id}.cpp")
  file(WRITE "${_src}" "#include <${_h}>\n")
  execute_process(
    COMMAND "${AVR_CXX}" ${_flags} -I "${INCLUDE_DIR}" "${_src}"
    RESULT_VARIABLE _rc OUTPUT_VARIABLE _out ERROR_VARIABLE _out)
  if(_rc EQUAL 0)
    message("ok      ${_h}")
  else()
    message("FAILED  ${_h}\n${_out}")
    list(APPEND _failed "${_h}")
  endif()
endforeach()

if(_failed)
  list(JOIN _failed ", " _list)
  message(FATAL_ERROR "avr-g++ (${_flags}) rejects: ${_list}")
endif()
