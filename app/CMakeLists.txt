# app/: the `glint` command line (C++17, host only).
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(Threads REQUIRED)

# Everything but main(), so tests/app can link it and call run_detect(),
# run_simulate(). `glint simulate` runs the simulator (sim/, glint::sim).
add_library(glint_app_lib STATIC
  atomic_file.cpp
  compare.cpp
  csv_reader.cpp
  demo.cpp
  detect.cpp
  experiment.cpp
  simulate.cpp
)
target_include_directories(glint_app_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(glint_app_lib PUBLIC glint::core glint::sim nlohmann_json::nlohmann_json Threads::Threads)

add_executable(glint main.cpp)
target_link_libraries(glint PRIVATE glint_app_lib CLI11::CLI11)

# The real binary end to end (tests/app/cli_simulate.cmake): a bad scenario is
# exit 2 and no output; `glint detect` on a simulated trace gives the
# simulator's events. (Registered here, beside the target it runs.)
add_test(NAME app.cli_simulate
  COMMAND ${CMAKE_COMMAND}
    -DGLINT=$<TARGET_FILE:glint>
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/cli_simulate
    -P ${PROJECT_SOURCE_DIR}/tests/app/cli_simulate.cmake)
set_tests_properties(app.cli_simulate PROPERTIES TIMEOUT 300)
