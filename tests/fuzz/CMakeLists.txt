# libFuzzer targets for every decoder of outside input: the agent link as the agent and as
# the server see it, the .omlog reader with its decoders, the SSL log reader, and the
# command-line values parsed by hand (--fault, replay times, the number validators), and
# what a browser sends the live view (the HTTP request head, steering requests).
# Built only with the `fuzz` preset (clang, -DOMNI_FUZZ=ON); ./dev.sh test runs each for a
# bounded time on the seed corpus in corpus/<target>/.
foreach(target agent_datagram server_datagram omlog ssl_log cli_values view_request)
  add_executable(${target}_fuzz ${target}_fuzz.cpp)
  target_link_options(${target}_fuzz PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(agent_datagram_fuzz PRIVATE omni::robot_agent omni::proto)
target_link_libraries(server_datagram_fuzz PRIVATE omni::proto)
target_link_libraries(omlog_fuzz PRIVATE omni::replay_format)
target_link_libraries(ssl_log_fuzz PRIVATE omni::replay)
target_link_libraries(cli_values_fuzz PRIVATE omni::replay omni::server omni::cli)
target_link_libraries(view_request_fuzz PRIVATE omni::server_view)
add_custom_target(fuzz_targets DEPENDS agent_datagram_fuzz server_datagram_fuzz omlog_fuzz ssl_log_fuzz cli_values_fuzz view_request_fuzz)
