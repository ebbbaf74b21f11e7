add_executable(core_tests checks_test.cpp sim_time_test.cpp hex_test.cpp exact_math_test.cpp helper_thread_test.cpp)
target_link_libraries(core_tests PRIVATE omni::core GTest::gtest_main GTest::gmock omni::warnings)
gtest_discover_tests(core_tests)

# The counting replacement of operator new for the no-allocation test executables.
add_library(omni_test_counting_new INTERFACE)
omni_include_root(omni_test_counting_new tests/core/counting_operator_new.hpp)
