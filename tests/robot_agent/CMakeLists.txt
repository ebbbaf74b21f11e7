add_executable(robot_agent_tests
  controller_field_test.cpp
  fault_detection_test.cpp
  rotating_frame_test.cpp
  slip_and_failure_test.cpp
  slippery_floor_test.cpp
  three_wheel_slip_test.cpp
  lifted_wheel_test.cpp
  traction_scale_test.cpp
)
target_link_libraries(robot_agent_tests PRIVATE omni::robot_agent omni::harness omni::field GTest::gtest_main GTest::gmock omni::warnings)
gtest_discover_tests(robot_agent_tests)

# Replaces the global operator new: its own executable.
add_executable(robot_agent_no_allocation_tests no_allocation_test.cpp)
target_link_libraries(robot_agent_no_allocation_tests PRIVATE omni::robot_agent omni::harness omni_test_counting_new GTest::gtest_main omni::warnings)
gtest_discover_tests(robot_agent_no_allocation_tests)
