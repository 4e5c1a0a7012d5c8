# app/: the `glint` command line (C++17, host only).
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(Threads REQUIRED)

# Everything but main(), so tests/app can link it and call run_detect(),
# run_simulate(). `glint simulate` runs the simulator (sim/, glint::sim).
add_library(glint_app_lib STATIC
  atomic_file.cpp
  csv_reader.cpp
  demo.cpp
  detect.cpp
  simulate.cpp
)
target_include_directories(glint_app_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(glint_app_lib PUBLIC glint::core glint::sim nlohmann_json::nlohmann_json Threads::Threads)

add_executable(glint main.cpp)
target_link_libraries(glint PRIVATE glint_app_lib CLI11::CLI11)
