cmake_minimum_required(VERSION 3.25)
project(glint VERSION 0.1.0 LANGUAGES CXX C)

# core/ is freestanding and header-only: every other part links glint::core.
add_subdirectory(core)

if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "avr")
  # AVR preset: the firmware images (and the core-on-AVR compile check).
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/firmware/CMakeLists.txt)
    add_subdirectory(firmware)
  else()
    message(WARNING "firmware/CMakeLists.txt does not exist yet: the avr build has nothing to build")
  endif()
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
# sim/, bench/ and tools/ are optional until they have a CMakeLists.txt.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim/CMakeLists.txt)
  add_subdirectory(sim)
endif()
add_subdirectory(app)
add_subdirectory(tests)
foreach(_dir bench tools)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_dir}/CMakeLists.txt)
    add_subdirectory(${_dir})
  endif()
endforeach()
