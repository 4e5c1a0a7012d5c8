# tools/: the synthetic-trace library used by tests and bench (sources live in
# tests/support/), the glint-synth / glint-score command-line tools, and their tests.
set(GLINT_SUPPORT_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../tests/support)

# Host-only synthesiser + scorer (STL, no other dependency). Same sources as
# the tests' glint_test_support library; built separately so tools/ and bench/
# do not depend on how tests/ is configured.
add_library(glint_synth STATIC ${GLINT_SUPPORT_DIR}/synth.cpp ${GLINT_SUPPORT_DIR}/score.cpp)
target_include_directories(glint_synth PUBLIC ${GLINT_SUPPORT_DIR})
# The synthesiser's random variates are the simulator's (header only: sim/rng.hpp).
target_include_directories(glint_synth PRIVATE ${PROJECT_SOURCE_DIR}/sim/include)
target_compile_features(glint_synth PUBLIC cxx_std_17)
add_library(glint::synth ALIAS glint_synth)

find_package(CLI11 REQUIRED)          # Debian: libcli11-dev
find_package(nlohmann_json REQUIRED)  # Debian: nlohmann-json3-dev

add_library(glint_tools_io STATIC trace_io.cpp)
target_include_directories(glint_tools_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(glint_tools_io PUBLIC glint_synth nlohmann_json::nlohmann_json)

add_executable(glint-synth glint_synth.cpp)
target_link_libraries(glint-synth PRIVATE glint_tools_io CLI11::CLI11)

add_executable(glint-score glint_score.cpp)
target_link_libraries(glint-score PRIVATE glint_tools_io CLI11::CLI11)

find_package(GTest)                   # Debian: libgtest-dev
if(GTest_FOUND)
  include(GoogleTest)
  add_executable(glint_tools_tests tests/test_synth.cpp tests/test_score.cpp tests/test_io.cpp)
  target_link_libraries(glint_tools_tests PRIVATE glint_tools_io GTest::gtest_main)
  target_compile_definitions(glint_tools_tests PRIVATE
    GLINT_SYNTH_EXE="$<TARGET_FILE:glint-synth>" GLINT_SCORE_EXE="$<TARGET_FILE:glint-score>")
  add_dependencies(glint_tools_tests glint-synth glint-score)
  gtest_discover_tests(glint_tools_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS tools)
else()
  message(STATUS "tools: GTest not found, glint_tools_tests not built")
endif()
