add_executable(kinematics_bench kinematics_bench.cpp)
target_link_libraries(kinematics_bench PRIVATE omni::kinematics benchmark::benchmark omni::warnings)

add_executable(field_bench field_bench.cpp)
target_link_libraries(field_bench PRIVATE omni::field benchmark::benchmark omni::warnings)

# The bare exchange probe (one datagram each way per agent process per tick, nothing
# else): a library, so match_bench and link_bench run it in the same invocation.
add_library(omni_exchange_probe exchange_probe.cpp)
add_library(omni::exchange_probe ALIAS omni_exchange_probe)
omni_include_root(omni_exchange_probe bench/exchange_probe.hpp)
target_link_libraries(omni_exchange_probe PUBLIC omni::core PRIVATE omni::warnings)

add_executable(exchange_probe exchange_probe_main.cpp)
target_link_libraries(exchange_probe PRIVATE omni::exchange_probe omni::cli omni::warnings)

add_executable(link_bench link_bench.cpp)
target_link_libraries(link_bench PRIVATE omni::exchange_probe omni::process omni::cli nlohmann_json::nlohmann_json omni::warnings)
target_compile_definitions(link_bench PRIVATE OMNITEAM_SERVER="$<TARGET_FILE:omniteam-server>"
                                              OMNITEAM_AGENT="$<TARGET_FILE:omniteam-agent>")
add_dependencies(link_bench omniteam-server omniteam-agent)

add_executable(agent_bench agent_bench.cpp)
target_link_libraries(agent_bench PRIVATE omni::robot_agent omni::harness benchmark::benchmark omni::warnings)

add_executable(match_bench match_bench.cpp)
target_link_libraries(match_bench PRIVATE omni::exchange_probe omni::process omni::core omni::cli nlohmann_json::nlohmann_json omni::warnings)
target_compile_definitions(match_bench PRIVATE OMNITEAM="$<TARGET_FILE:omniteam>")
add_dependencies(match_bench omniteam)

add_executable(replay_bench replay_bench.cpp)
target_link_libraries(replay_bench PRIVATE omni::replay omni::server omni::harness benchmark::benchmark omni::warnings)

add_executable(fault_campaign fault_campaign.cpp)
target_link_libraries(fault_campaign PRIVATE omni::harness omni::cli nlohmann_json::nlohmann_json omni::warnings)

add_executable(motion_bench motion_bench.cpp)
target_link_libraries(motion_bench PRIVATE omni::harness omni::cli nlohmann_json::nlohmann_json omni::warnings)

add_executable(ssl_bench ssl_bench.cpp)
target_link_libraries(ssl_bench PRIVATE omni::server benchmark::benchmark omni::warnings)

# Loopback UDP sockets for the benches that play an outside program against a match.
add_library(omni_bench_loopback_udp INTERFACE)
omni_include_root(omni_bench_loopback_udp bench/loopback_udp.hpp)

add_executable(ssl_latency ssl_latency.cpp)
target_link_libraries(ssl_latency PRIVATE omni_bench_loopback_udp omni::proto omni::process omni::replay omni::cli omni::warnings)
target_compile_definitions(ssl_latency PRIVATE OMNITEAM="$<TARGET_FILE:omniteam>")
add_dependencies(ssl_latency omniteam)

add_executable(ssl_sync_bench ssl_sync_bench.cpp)
target_link_libraries(ssl_sync_bench PRIVATE omni_bench_loopback_udp omni::proto omni::process omni::cli omni::warnings)
target_compile_definitions(ssl_sync_bench PRIVATE OMNITEAM="$<TARGET_FILE:omniteam>")
add_dependencies(ssl_sync_bench omniteam)
