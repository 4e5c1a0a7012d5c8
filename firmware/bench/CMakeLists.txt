# The two bench images; see bench_main.cpp for what each measures and
# firmware/bench-avr.sh for how the numbers are derived from them.
function(glint_bench_image name pipeline)
  add_executable(${name} bench_main.cpp)
  target_compile_definitions(${name} PRIVATE GLINT_BENCH_PIPELINE=${pipeline})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # -gdwarf-4: line/inline info for bench-avr.sh's avr-addr2line profile. It adds only
  # .debug_* sections; .text/.data/.bss (what the budgets count) are unchanged.
  target_compile_options(${name} PRIVATE -gdwarf-4)
  target_link_libraries(${name} PRIVATE glint::core)
  target_link_options(${name} PRIVATE "-Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map")
  # Per-section sizes in the build log (the budgets are checked by bench-avr.sh).
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${GLINT_AVR_SIZE} -A $<TARGET_FILE:${name}>
    VERBATIM)
endfunction()

glint_bench_image(bench_pipeline 1)
glint_bench_image(bench_baseline 0)

# The core's inline-assembly arithmetic checked on the target (bench-avr.sh).
add_executable(bench_selftest selftest_main.cpp)
target_include_directories(bench_selftest PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bench_selftest PRIVATE glint::core)
