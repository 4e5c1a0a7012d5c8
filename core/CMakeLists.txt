# glint::core — freestanding, header-only C++ (C++14 subset so avr-g++ 5.4 builds it).
add_library(glint_core INTERFACE)
add_library(glint::core ALIAS glint_core)
target_include_directories(glint_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
