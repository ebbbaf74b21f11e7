# An example omniteam strategy plug-in: a separate small CMake project that needs only
# the public header omniteam/strategy_plugin.h. Against an installed omniteam
# (`cmake --install build/release --prefix PREFIX`):
#   cmake -S examples/strategy_plugin -B build/plugin -DCMAKE_PREFIX_PATH=PREFIX
# or against the source tree:
#   cmake -S examples/strategy_plugin -B build/plugin -DOMNITEAM_INCLUDE_DIR=$PWD/strategy/include
# then
#   cmake --build build/plugin
#   build/release/bin/omniteam match --blue build/plugin/libchaser_strategy.so
cmake_minimum_required(VERSION 3.16)
project(chaser_strategy LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(OMNITEAM_INCLUDE_DIR "" CACHE PATH "Where omniteam/strategy_plugin.h is (empty: find_package(omniteam))")
add_library(chaser_strategy SHARED chaser.cpp)
if(OMNITEAM_INCLUDE_DIR)
  target_include_directories(chaser_strategy PRIVATE ${OMNITEAM_INCLUDE_DIR})
else()
  find_package(omniteam 0.1 REQUIRED CONFIG)
  target_link_libraries(chaser_strategy PRIVATE omniteam::strategy_plugin)
endif()
set_target_properties(chaser_strategy PROPERTIES CXX_VISIBILITY_PRESET hidden)
