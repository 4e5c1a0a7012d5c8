cmake_minimum_required(VERSION 3.25)
project(glint VERSION 0.1.0 LANGUAGES CXX C)

# core/ is freestanding and header-only: every other part links glint::core.
add_subdirectory(core)

if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "avr")
  # AVR preset: the firmware images (and the core-on-AVR compile check).
  add_subdirectory(firmware)
  return()
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

option(GLINT_WERROR "Treat warnings as errors" ON)
add_compile_options(-Wall -Wextra)
if(GLINT_WERROR)
  add_compile_options(-Werror)
endif()

enable_testing()
add_subdirectory(app)
add_subdirectory(tests)
add_subdirectory(bench)
add_subdirectory(tools)
