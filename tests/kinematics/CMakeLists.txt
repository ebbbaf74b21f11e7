add_executable(kinematics_tests
  paper_closed_forms_test.cpp
  kinematics_properties_test.cpp
  wheel_layout_test.cpp
  degraded_allocation_test.cpp
  static_loads_test.cpp
  frames_test.cpp
  layout_analysis_test.cpp
  traction_shares_test.cpp
  line_minimum_test.cpp
)
omni_include_root(kinematics_tests tests/kinematics/test_support.hpp)
target_link_libraries(kinematics_tests PRIVATE omni::kinematics GTest::gtest_main GTest::gmock omni::warnings)
gtest_discover_tests(kinematics_tests)

# The no-allocation check needs Eigen's allocation guard compiled in.
add_executable(kinematics_no_malloc_tests no_malloc_test.cpp)
target_compile_definitions(kinematics_no_malloc_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC)
# Eigen's guard is an eigen_assert, which NDEBUG (Release) would compile out.
target_compile_options(kinematics_no_malloc_tests PRIVATE -UNDEBUG)
omni_include_root(kinematics_no_malloc_tests tests/kinematics/test_support.hpp)
target_link_libraries(kinematics_no_malloc_tests PRIVATE omni::kinematics GTest::gtest_main omni::warnings)
gtest_discover_tests(kinematics_no_malloc_tests)
