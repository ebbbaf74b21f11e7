add_executable(server_tests health_monitor_test.cpp non_omnidirectional_test.cpp agent_hub_input_test.cpp state_hash_pin_test.cpp tick_loop_test.cpp
                            referee_test.cpp match_test.cpp match_config_test.cpp)
target_compile_definitions(server_tests PRIVATE OMNI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(server_tests PRIVATE omni::server omni::server_config omni::harness GTest::gtest_main GTest::gmock omni::warnings)
gtest_discover_tests(server_tests)
# Replaces the global operator new: its own executable.
add_executable(server_no_allocation_tests vision_tick_allocation_test.cpp)
target_link_libraries(server_no_allocation_tests PRIVATE omni::server omni::harness GTest::gtest_main omni::warnings)
gtest_discover_tests(server_no_allocation_tests)
