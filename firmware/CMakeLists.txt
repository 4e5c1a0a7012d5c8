# firmware/ - AVR images around core/. Configured only through the avr
# toolchain (cmake --preset avr, cmake/avr-toolchain.cmake); the root
# CMakeLists.txt adds this directory only when cross-compiling for avr.
#
#   bench/     bench_pipeline.elf / bench_baseline.elf: the core pipeline's
#              flash, RAM, cycles and stack, measured by `make bench-avr`
#              (firmware/bench-avr.sh + the simavr harness in bench-avr/).
#   (later)    the motor-board firmware proper, kept apart from bench/.
if(NOT CMAKE_CROSSCOMPILING OR NOT CMAKE_SYSTEM_PROCESSOR STREQUAL "avr")
  message(FATAL_ERROR "firmware/ builds only with cmake/avr-toolchain.cmake (cmake --preset avr)")
endif()
if(NOT CMAKE_CXX_FLAGS MATCHES "-mmcu=${GLINT_MCU}( |$)")
  message(FATAL_ERROR "GLINT_MCU=${GLINT_MCU} but CMAKE_CXX_FLAGS='${CMAKE_CXX_FLAGS}': "
                      "the part is fixed at the first configure; use a fresh build directory")
endif()

find_program(GLINT_AVR_SIZE avr-size REQUIRED)

add_subdirectory(bench)
