# The server, one target per part (docs/architecture.md):
#   runtime/  the tick loop, the clocks, the command-source interface, scripted scenarios,
#             what an agent is told about its robot
#   link/     the UDP agent hub and its report
#   match/    referee, health monitor, the match flow and how a match is set up
#   config/   the match configuration file: read, defaults, checks, to and from options
#   ssl/      the Small Size League's protocols: live SSL-Vision output, Referee messages
#   record/   the match log: header, frame capture, the recorder
#   view/     the live view: the viewer page served, its stream of frames, steering
#   run/      a whole run assembled (world, link, loop, recorder, summary) for the mains
#   harness/  the in-process link: links the runtime and the firmware on purpose, so no
#             server library does
# and the omniteam-server executable.
add_library(omni_server_runtime runtime/tick_loop.cpp runtime/tick_record.cpp runtime/event.cpp runtime/clock_driver.cpp
                                runtime/scenario.cpp runtime/robot_description.cpp)
add_library(omni::server_runtime ALIAS omni_server_runtime)
omni_include_root(omni_server_runtime server/runtime)
target_link_libraries(omni_server_runtime PUBLIC omni::core omni::field omni::proto omni::strategy PRIVATE omni::warnings)

add_library(omni_server_link link/agent_hub.cpp link/link_report.cpp)
add_library(omni::server_link ALIAS omni_server_link)
omni_include_root(omni_server_link server/link)
target_link_libraries(omni_server_link PUBLIC omni::server_runtime nlohmann_json::nlohmann_json PRIVATE omni::warnings)

# ssl/: the Small Size League's protocols (live vision and referee messages out); below match/, whose options hold its settings.
add_library(omni_server_ssl ssl/udp_sender.cpp ssl/udp_listener.cpp ssl/vision_options.cpp ssl/vision_packets.cpp ssl/vision_capture.cpp ssl/vision_publisher.cpp ssl/referee_publisher.cpp ssl/external_team.cpp ssl/simulation_control_port.cpp ssl/grsim_port.cpp ssl/referee_input.cpp ssl/synchronous_simulation.cpp)
add_library(omni::server_ssl ALIAS omni_server_ssl)
omni_include_root(omni_server_ssl server/ssl)
target_link_libraries(omni_server_ssl PUBLIC omni::server_runtime omni::kinematics omni::strategy PRIVATE omni::warnings)

add_library(omni_server_match match/referee.cpp match/health_monitor.cpp match/match.cpp match/match_setup.cpp
                              match/summary_schema.cpp)
add_library(omni::server_match ALIAS omni_server_match)
omni_include_root(omni_server_match server/match)
target_link_libraries(omni_server_match PUBLIC omni::server_runtime omni::server_link omni::server_ssl omni::strategy PRIVATE omni::warnings)

add_library(omni_server_config config/match_config.cpp config/match_flags.cpp)
add_library(omni::server_config ALIAS omni_server_config)
omni_include_root(omni_server_config server/config)
target_link_libraries(omni_server_config PUBLIC omni::server_match omni::cli PRIVATE omni::warnings)

add_library(omni_server_record record/match_log.cpp record/match_recorder.cpp)
add_library(omni::server_record ALIAS omni_server_record)
omni_include_root(omni_server_record server/record)
target_compile_definitions(omni_server_record PRIVATE OMNITEAM_VERSION="${PROJECT_VERSION}")
target_link_libraries(omni_server_record PUBLIC omni::server_match omni::server_config omni::replay_format PRIVATE omni::warnings)

# view/: the live view in a browser (the page, its stream, steering); above record/, whose frame capture it streams.
add_library(omni_server_view view/http_server.cpp view/steering.cpp view/live_view.cpp)
add_library(omni::server_view ALIAS omni_server_view)
omni_include_root(omni_server_view server/view)
target_link_libraries(omni_server_view PUBLIC omni::server_record omni::replay_viewer omni::server_ssl PRIVATE omni::asio omni::warnings)

add_library(omni_server run/clock_report.cpp run/match_runner.cpp run/scenario_runner.cpp run/scenario_setup.cpp)
add_library(omni::server ALIAS omni_server)
omni_include_root(omni_server server/run)
target_link_libraries(omni_server PUBLIC omni::server_record omni::server_view omni::server_match omni::server_link omni::server_runtime
                                         nlohmann_json::nlohmann_json PRIVATE omni::warnings)

add_library(omni_harness harness/inproc_link.cpp harness/rig.cpp)
add_library(omni::harness ALIAS omni_harness)
omni_include_root(omni_harness server/harness)
target_link_libraries(omni_harness PUBLIC omni::server_runtime omni::robot_agent PRIVATE omni::warnings)

add_executable(omniteam-server main.cpp)
target_link_libraries(omniteam-server PRIVATE omni::server omni::server_config omni::harness omni::cli nlohmann_json::nlohmann_json omni::warnings)
add_dependencies(omniteam-server omniteam-strategy-host)
