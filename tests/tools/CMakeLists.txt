add_executable(tools_tests layout_command_test.cpp child_process_test.cpp command_line_values_test.cpp)
target_link_libraries(tools_tests PRIVATE omni::tools omni::process GTest::gtest_main GTest::gmock omni::warnings)
# The end-to-end tests run the real `omniteam` binary.
target_compile_definitions(tools_tests PRIVATE OMNITEAM_BINARY="$<TARGET_FILE:omniteam>")
add_dependencies(tools_tests omniteam)
gtest_discover_tests(tools_tests)
