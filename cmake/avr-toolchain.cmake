# cmake/avr-toolchain.cmake - cross toolchain for the motor-board firmware.
#
#   cmake --preset avr                      (toolchainFile = this file, build/avr)
#   cmake -S . -B build/avr -DCMAKE_TOOLCHAIN_FILE=cmake/avr-toolchain.cmake \
#         [-DGLINT_MCU=atmega328p]
#
# Debian: apt-get install gcc-avr avr-libc binutils-avr (avr-g++ 5.4.0, so the
# firmware and core/ compile as C++14).
#
# GLINT_MCU selects the part (atmega88 = the paper's motor board, default;
# atmega328p). It is baked into the compile and link flags at the first
# configure of a build directory; to change it use a fresh build directory
# (firmware/CMakeLists.txt refuses a directory whose flags disagree).

set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR avr)

set(GLINT_MCU "atmega88" CACHE STRING "AVR part for the firmware: atmega88 or atmega328p")
set_property(CACHE GLINT_MCU PROPERTY STRINGS atmega88 atmega328p)
if(NOT GLINT_MCU MATCHES "^(atmega88|atmega328p)$")
  message(FATAL_ERROR "GLINT_MCU='${GLINT_MCU}': supported parts are atmega88 and atmega328p")
endif()
# try_compile() projects re-read this file; hand them the same part.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES GLINT_MCU)
# Only static libraries are needed to probe the compilers (no startup code).
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

find_program(GLINT_AVR_GCC avr-gcc)
find_program(GLINT_AVR_GXX avr-g++)
if(NOT GLINT_AVR_GCC OR NOT GLINT_AVR_GXX)
  message(FATAL_ERROR "avr-gcc/avr-g++ not found: apt-get install gcc-avr avr-libc binutils-avr")
endif()
set(CMAKE_C_COMPILER "${GLINT_AVR_GCC}")
set(CMAKE_CXX_COMPILER "${GLINT_AVR_GXX}")
# avr-objcopy, avr-objdump, avr-nm, avr-ar ... are found from the avr- prefix.

set(_glint_avr_common
    "-Os -mmcu=${GLINT_MCU} -DF_CPU=8000000UL -ffunction-sections -fdata-sections -Wall -Wextra -Werror")
set(CMAKE_C_FLAGS_INIT "${_glint_avr_common}")
set(CMAKE_CXX_FLAGS_INIT "-std=c++14 ${_glint_avr_common} -fno-exceptions -fno-rtti")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,--gc-sections")
# Keep -Os whatever CMAKE_BUILD_TYPE a preset picks: CMake's defaults would
# add -O3 / -O2 / -O0 after it and change what the budgets measure. The
# per-configuration flags are seeded in the cache here, before CMake's GNU
# module would seed them (it only fills cache entries that do not exist yet).
foreach(_lang C CXX)
  set(CMAKE_${_lang}_FLAGS_DEBUG "-Os -g" CACHE STRING "avr: -Os in every configuration")
  set(CMAKE_${_lang}_FLAGS_RELEASE "-Os -DNDEBUG" CACHE STRING "avr: -Os in every configuration")
  set(CMAKE_${_lang}_FLAGS_MINSIZEREL "-Os -DNDEBUG" CACHE STRING "avr: -Os in every configuration")
  set(CMAKE_${_lang}_FLAGS_RELWITHDEBINFO "-Os -g -DNDEBUG" CACHE STRING "avr: -Os in every configuration")
endforeach()
set(CMAKE_EXECUTABLE_SUFFIX ".elf")
set(CMAKE_EXECUTABLE_SUFFIX_C ".elf")
set(CMAKE_EXECUTABLE_SUFFIX_CXX ".elf")

# Never pick up host libraries or headers.
set(CMAKE_FIND_ROOT_PATH /usr/lib/avr)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
