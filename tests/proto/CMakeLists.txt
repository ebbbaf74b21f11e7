add_executable(proto_tests control_tick_decode_test.cpp)
target_link_libraries(proto_tests PRIVATE omni::proto GTest::gtest_main omni::warnings)
gtest_discover_tests(proto_tests)
