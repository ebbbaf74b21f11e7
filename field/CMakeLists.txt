# The simulated world: field geometry, robots with per-wheel motor and traction physics,
# ball, kicker, dribbler, sensors, faults. Box2D stays private to this library.
add_library(omni_field
  field_spec.cpp
  robot_spec.cpp
  world.cpp
  detail/wheel_model.cpp
  detail/traction_four_avx.cpp
  detail/ball_model.cpp
  detail/sensor_model.cpp
  detail/box2d_timer.cpp
  detail/box2d_polygon_aabb.cpp
  detail/box2d_synchronize.cpp
  detail/box2d_collide_polygons.cpp
)
# The broad-phase memo and the polygon contact's search must work out transforms and
# distances with the library's own operations, never a fused multiply-add the compiler might
# contract them into.
set_source_files_properties(detail/box2d_synchronize.cpp detail/box2d_collide_polygons.cpp PROPERTIES COMPILE_OPTIONS
                            -ffp-contract=off)
add_library(omni::field ALIAS omni_field)
omni_include_root(omni_field field)
target_link_libraries(omni_field PUBLIC omni::core omni::kinematics PRIVATE box2d::box2d omni::warnings ${CMAKE_DL_LIBS})
