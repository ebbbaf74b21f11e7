add_executable(server_tests health_monitor_test.cpp agent_hub_input_test.cpp state_hash_pin_test.cpp tick_loop_test.cpp
                            referee_test.cpp match_test.cpp)
target_link_libraries(server_tests PRIVATE omni::server omni::harness GTest::gtest_main GTest::gmock omni::warnings)
gtest_discover_tests(server_tests)
