# The robot's firmware: the control loop (controller), the transport-free agent session,
# and the UDP client of the omniteam-agent process.
add_library(omni_robot_agent
  controller.cpp
  traction_scale.cpp
  agent_session.cpp
)
add_library(omni::robot_agent ALIAS omni_robot_agent)
omni_include_root(omni_robot_agent robot_agent/controller.hpp robot_agent/traction_scale.hpp robot_agent/agent_session.hpp)
target_link_libraries(omni_robot_agent PUBLIC omni::core omni::kinematics omni::proto PRIVATE omni::warnings)

# The UDP client is its own small library: only the agent process needs Asio.
add_library(omni_agent_client agent_client.cpp)
add_library(omni::agent_client ALIAS omni_agent_client)
omni_include_root(omni_agent_client robot_agent/agent_client.hpp)
target_link_libraries(omni_agent_client PUBLIC omni::robot_agent PRIVATE omni::asio omni::warnings)

add_executable(omniteam-agent main.cpp)
target_link_libraries(omniteam-agent PRIVATE omni::agent_client omni::cli omni::warnings)
if(OMNI_STATIC_AGENT)
  # One static image (top-level CMakeLists.txt, OMNI_STATIC_AGENT): one process per robot,
  # each woken every control tick to cold caches, touches less with one image than seven.
  set_target_properties(omniteam-agent PROPERTIES OMNI_STATIC_LINK ON)
  target_link_options(omniteam-agent PRIVATE -static-pie)
endif()
