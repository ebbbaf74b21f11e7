add_executable(core_tests checks_test.cpp sim_time_test.cpp hex_test.cpp exact_math_test.cpp helper_thread_test.cpp)
target_link_libraries(core_tests PRIVATE omni::core GTest::gtest_main GTest::gmock omni::warnings)
gtest_discover_tests(core_tests)
