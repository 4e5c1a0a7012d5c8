# sim/: host physics (C++17, STL allowed). Sources found by globbing src/*.cpp.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(TBB REQUIRED)

# sim/physics.toml is THE place of every physics parameter: embedded into
# the library as text (physics_toml_text()) and parsed at first use.
set(_phys ${CMAKE_CURRENT_SOURCE_DIR}/physics.toml)
set(_phys_cpp ${CMAKE_CURRENT_BINARY_DIR}/physics_toml.cpp)
add_custom_command(
  OUTPUT ${_phys_cpp}
  COMMAND ${CMAKE_COMMAND} -DIN=${_phys} -DOUT=${_phys_cpp} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${_phys} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "embedding sim/physics.toml")

file(GLOB GLINT_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(glint_sim STATIC ${GLINT_SIM_SOURCES} ${_phys_cpp})
add_library(glint::sim ALIAS glint_sim)
target_include_directories(glint_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glint_sim PUBLIC glint::core PRIVATE PkgConfig::TOMLPP TBB::tbb)
# Same seed, same bytes (DESIGN.md) on every machine and build type: no
# floating-point contraction anywhere in the simulator or in code that
# inlines its headers (GCC's default -ffp-contract=fast would fuse a*b+c
# into an FMA on aarch64 or with -march=native; on x86-64 without -mfma
# there is nothing to fuse, so nothing changes there).
target_compile_options(glint_sim PUBLIC -ffp-contract=off)
# The per-cycle code (the drive, the robot's cycle with its optics, noise
# and the core pipeline inlined): -O3 outside Debug builds, and sqrt without
# the errno branch. Neither changes a result (no -ffast-math; contraction
# off, above), only the instruction count.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/drive.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/robot.cpp
  PROPERTIES COMPILE_OPTIONS "$<$<NOT:$<CONFIG:Debug>>:-O3>;-fno-math-errno")
