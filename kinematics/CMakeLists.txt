# The paper's mathematics: wheel layouts, coupling matrices, degraded allocation,
# layout analysis. No I/O; depends on Eigen only.
add_library(omni_kinematics
  wheel_layout.cpp
  kinematics.cpp
  degraded_allocation.cpp
  layout_analysis.cpp
  static_loads.cpp
  checks.cpp
  detail/linear_algebra.cpp
)
add_library(omni::kinematics ALIAS omni_kinematics)
target_include_directories(omni_kinematics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omni_kinematics PUBLIC Eigen3::Eigen PRIVATE omni::warnings)
