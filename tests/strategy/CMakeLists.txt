add_library(wrong_abi_plugin SHARED wrong_abi_plugin.cpp)
target_include_directories(wrong_abi_plugin PRIVATE ${PROJECT_SOURCE_DIR}/strategy/include)
add_library(no_entry_plugin SHARED no_entry_plugin.cpp)
# Built the way a plug-in of ABI version 1 was: with its own copy of version 1's declarations.
add_library(v1_plugin SHARED v1_plugin.cpp)
# Plug-ins that crash, abort, hang, hoard memory and snoop on purpose (process isolation tests).
set(omni_misbehaviours crash abort hang hoard snoop)
foreach(behaviour IN LISTS omni_misbehaviours)
  list(FIND omni_misbehaviours ${behaviour} index)
  math(EXPR number "${index} + 1")
  add_library(misbehaving_${behaviour}_plugin SHARED misbehaving_plugin.cpp)
  target_include_directories(misbehaving_${behaviour}_plugin PRIVATE ${PROJECT_SOURCE_DIR}/strategy/include)
  target_compile_definitions(misbehaving_${behaviour}_plugin PRIVATE MISBEHAVIOUR=${number})
endforeach()

add_executable(strategy_tests strategy_test.cpp)
target_link_libraries(strategy_tests PRIVATE omni::strategy GTest::gtest_main GTest::gmock omni::warnings)
target_compile_definitions(strategy_tests PRIVATE EXAMPLE_STRATEGY="${OMNI_EXAMPLE_STRATEGY}"
                                                  WRONG_ABI_PLUGIN="$<TARGET_FILE:wrong_abi_plugin>"
                                                  NO_ENTRY_PLUGIN="$<TARGET_FILE:no_entry_plugin>"
                                                  V1_PLUGIN="$<TARGET_FILE:v1_plugin>")
add_dependencies(strategy_tests example_strategy wrong_abi_plugin no_entry_plugin v1_plugin omniteam-strategy-host)
gtest_discover_tests(strategy_tests)
