add_executable(proto_tests link_auth_test.cpp link_decode_test.cpp)
target_link_libraries(proto_tests PRIVATE omni::proto GTest::gtest_main omni::warnings)
gtest_discover_tests(proto_tests)

# Replaces the global operator new: its own executable.
add_executable(proto_no_allocation_tests link_decode_allocation_test.cpp)
target_link_libraries(proto_no_allocation_tests PRIVATE omni::proto omni_test_counting_new GTest::gtest_main omni::warnings)
gtest_discover_tests(proto_no_allocation_tests)
