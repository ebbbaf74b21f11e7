add_executable(field_tests
  wheel_physics_test.cpp
  ball_test.cpp
  world_test.cpp
  ball_and_sensor_model_test.cpp
  box2d_timer_test.cpp
  box2d_polygon_aabb_test.cpp
  box2d_synchronize_test.cpp
  box2d_collide_polygons_test.cpp
  traction_pair_test.cpp
)
omni_include_root(field_tests tests/field/field_test_support.hpp tests/field/box2d_library.hpp)
target_link_libraries(field_tests PRIVATE omni::field box2d::box2d GTest::gtest_main GTest::gmock ${CMAKE_DL_LIBS} omni::warnings)
gtest_discover_tests(field_tests)
