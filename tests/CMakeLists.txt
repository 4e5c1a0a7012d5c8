# tests/: one gtest executable per test directory, files found by globbing
# (add a .cpp to tests/core/ or tests/app/ and it is built; no CMake edit).
#
#   tests/support/*.cpp -> glint_test_support (static library; include dir
#                          tests/support), linked by every test executable
#   tests/core/*.cpp    -> glint_core_tests
#   tests/app/*.cpp     -> glint_app_tests
# plus script tests: core headers under avr-g++, and the real `glint` binary.
find_package(GTest REQUIRED)
include(GoogleTest)

# rapidcheck: Debian's package ships the rapidcheck_gtest integration as a
# header-only interface target; older/other builds may lack it, so fall back
# to the header and say so.
find_package(rapidcheck CONFIG REQUIRED
  PATHS /usr/lib/x86_64-linux-gnu/cmake/rapidcheck)
add_library(glint_rapidcheck INTERFACE)
target_link_libraries(glint_rapidcheck INTERFACE rapidcheck)
if(TARGET rapidcheck_gtest)
  target_link_libraries(glint_rapidcheck INTERFACE rapidcheck_gtest)
  target_compile_definitions(glint_rapidcheck INTERFACE GLINT_HAVE_RAPIDCHECK_GTEST=1)
else()
  find_path(GLINT_RAPIDCHECK_GTEST_H rapidcheck/gtest.h)
  if(GLINT_RAPIDCHECK_GTEST_H)
    target_include_directories(glint_rapidcheck INTERFACE ${GLINT_RAPIDCHECK_GTEST_H})
    target_compile_definitions(glint_rapidcheck INTERFACE GLINT_HAVE_RAPIDCHECK_GTEST=1)
  else()
    message(STATUS "rapidcheck without gtest integration: use rc::check() inside TEST()")
    target_compile_definitions(glint_rapidcheck INTERFACE GLINT_HAVE_RAPIDCHECK_GTEST=0)
  endif()
endif()

# --- shared test support -------------------------------------------------
file(GLOB GLINT_TEST_SUPPORT_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
if(GLINT_TEST_SUPPORT_SOURCES)
  add_library(glint_test_support STATIC ${GLINT_TEST_SUPPORT_SOURCES})
  set(_support_scope PUBLIC)
else()
  # Nothing to compile yet (maybe headers only): an interface target, so
  # the test executables can link it either way.
  add_library(glint_test_support INTERFACE)
  set(_support_scope INTERFACE)
endif()
target_include_directories(glint_test_support ${_support_scope} ${CMAKE_CURRENT_SOURCE_DIR}/support)
# synth.cpp uses the simulator's random variates (header only: sim/rng.hpp).
target_include_directories(glint_test_support ${_support_scope} ${PROJECT_SOURCE_DIR}/sim/include)
target_link_libraries(glint_test_support ${_support_scope}
  glint::core GTest::gtest glint_rapidcheck)
if(TARGET GTest::gmock)  # libgmock-dev
  target_link_libraries(glint_test_support ${_support_scope} GTest::gmock)
endif()

# --- one gtest executable per directory ----------------------------------
# glint_add_test_dir(<dir> <target> [LIBS...]): skipped while <dir> has no .cpp.
function(glint_add_test_dir dir target)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(NOT _sources)
    message(STATUS "tests/${dir}/ has no .cpp files yet: ${target} not built")
    return()
  endif()
  add_executable(${target} ${_sources})
  target_link_libraries(${target} PRIVATE glint_test_support GTest::gtest_main ${ARGN})
  # PRE_TEST: list the tests when ctest runs, not at every build.
  gtest_discover_tests(${target}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    TEST_PREFIX "${dir}."
    PROPERTIES TIMEOUT 600)
endfunction()

glint_add_test_dir(core glint_core_tests)
glint_add_test_dir(app glint_app_tests glint_app_lib)
if(TARGET glint_sim)
  glint_add_test_dir(sim glint_sim_tests glint::sim)
endif()

# --- core headers compile with avr-g++ ------------------------------------
find_program(GLINT_AVR_CXX avr-g++)
if(NOT GLINT_AVR_CXX)
  message(STATUS "avr-g++ not found: test core.headers_compile_with_avr_gcc will be skipped")
  set(GLINT_AVR_CXX "")
endif()
add_test(NAME core.headers_compile_with_avr_gcc
  COMMAND ${CMAKE_COMMAND}
    -DAVR_CXX=${GLINT_AVR_CXX}
    -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/core/include
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/avr_header_check
    -P ${PROJECT_SOURCE_DIR}/cmake/GlintAvrHeaderCheck.cmake)
set_tests_properties(core.headers_compile_with_avr_gcc PROPERTIES
  SKIP_REGULAR_EXPRESSION "SKIPPED:" TIMEOUT 300)

# --- the real `glint` binary ----------------------------------------------
# Bad trace, missing trace, bad option: exit 2 and no output; good trace: exit 0.
add_test(NAME app.cli_detect
  COMMAND ${CMAKE_COMMAND}
    -DGLINT=$<TARGET_FILE:glint>
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/cli_detect
    -P ${CMAKE_CURRENT_SOURCE_DIR}/app/cli_detect.cmake)
set_tests_properties(app.cli_detect PROPERTIES TIMEOUT 120)

# --- compile-time configuration errors ------------------------------------
# A wrong phase timing must be a compile error with a message that says why.
add_test(NAME core.phase_timing_wrong_is_compile_error
  COMMAND ${CMAKE_CXX_COMPILER} -std=c++17 -fsyntax-only
    -I${PROJECT_SOURCE_DIR}/core/include
    ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/phase_timing_adc_too_slow.cpp)
set_tests_properties(core.phase_timing_wrong_is_compile_error PROPERTIES
  PASS_REGULAR_EXPRESSION "does not fit into a phase cycle")
