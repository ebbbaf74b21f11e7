# The paper's mathematics: wheel layouts, coupling matrices, degraded allocation,
# layout analysis. No I/O; depends on core and Eigen only.
add_library(omni_kinematics
  wheel_layout.cpp
  kinematics.cpp
  degraded_allocation.cpp
  layout_analysis.cpp
  static_loads.cpp
  least_squares.cpp
  traction_shares.cpp
  detail/linear_algebra.cpp
  detail/line_minimum.cpp
)
add_library(omni::kinematics ALIAS omni_kinematics)
omni_include_root(omni_kinematics kinematics)
target_link_libraries(omni_kinematics PUBLIC omni::core Eigen3::Eigen PRIVATE omni::warnings)
