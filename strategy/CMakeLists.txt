# Strategy plug-ins: the interface (plain value types), the host that runs one team's
# strategy safely, and the built-in strategies. No Box2D, Asio or server here.
add_library(omni_strategy
  host.cpp
  builtin.cpp
  plugin_loader.cpp
  process_strategy.cpp
  detail/wire.cpp
)
add_library(omni::strategy ALIAS omni_strategy)
omni_include_root(omni_strategy strategy)
target_include_directories(omni_strategy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(omni_strategy PUBLIC omni::core omni::kinematics PRIVATE omni::warnings ${CMAKE_DL_LIBS})

# External plug-ins run in this small host process, never inside the server.
add_executable(omniteam-strategy-host plugin_host_main.cpp)
target_link_libraries(omniteam-strategy-host PRIVATE omni::strategy omni::warnings)

# The plug-in interface is the one public header a strategy author needs; installed with
# a package target, so a plug-in project links omniteam::strategy_plugin after
# find_package(omniteam).
install(FILES include/omniteam/strategy_plugin.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/omniteam)
add_library(omni_strategy_plugin INTERFACE)
add_library(omniteam::strategy_plugin ALIAS omni_strategy_plugin)
set_target_properties(omni_strategy_plugin PROPERTIES EXPORT_NAME strategy_plugin)
target_include_directories(omni_strategy_plugin INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(TARGETS omni_strategy_plugin EXPORT omniteamTargets)

# The example plug-in is its own small CMake project that sees only that header, built
# here from the source tree (nothing is downloaded).
include(ExternalProject)
ExternalProject_Add(example_strategy
  SOURCE_DIR ${PROJECT_SOURCE_DIR}/examples/strategy_plugin
  BINARY_DIR ${PROJECT_BINARY_DIR}/examples/strategy_plugin
  CMAKE_ARGS -DOMNITEAM_INCLUDE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/include -DCMAKE_BUILD_TYPE=Release
             -DCMAKE_C_COMPILER=${CMAKE_C_COMPILER} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
  INSTALL_COMMAND ""
  BUILD_ALWAYS TRUE
  BUILD_BYPRODUCTS ${PROJECT_BINARY_DIR}/examples/strategy_plugin/libchaser_strategy.so)
set(OMNI_EXAMPLE_STRATEGY ${PROJECT_BINARY_DIR}/examples/strategy_plugin/libchaser_strategy.so CACHE INTERNAL "")
