# The match runtime: the tick loop, scenarios, the agent links (in-process and the
# UDP hub), and the omniteam-server executable.
add_library(omni_server
  robot_description.cpp
  scenario.cpp
  tick_loop.cpp
  inproc_link.cpp
  agent_hub.cpp
  link_report.cpp
  clock_driver.cpp
  scenario_setup.cpp
  referee.cpp
  health_monitor.cpp
  match.cpp
  match_setup.cpp
  match_log.cpp
  match_recorder.cpp
  match_runner.cpp
)
add_library(omni::server ALIAS omni_server)
target_compile_definitions(omni_server PRIVATE OMNITEAM_VERSION="${PROJECT_VERSION}")
omni_include_root(omni_server server)
target_link_libraries(omni_server PUBLIC omni::field omni::proto omni::replay_format omni::robot_agent omni::strategy nlohmann_json::nlohmann_json
                                   PRIVATE omni::warnings)

add_executable(omniteam-server main.cpp)
target_link_libraries(omniteam-server PRIVATE omni::server omni::cli nlohmann_json::nlohmann_json omni::warnings)
add_dependencies(omniteam-server omniteam-strategy-host)
