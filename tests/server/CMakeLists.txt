add_executable(server_tests health_monitor_test.cpp non_omnidirectional_test.cpp agent_hub_input_test.cpp state_hash_pin_test.cpp tick_loop_test.cpp view_test.cpp
                            referee_test.cpp match_test.cpp match_config_test.cpp inproc_threads_test.cpp)
target_compile_definitions(server_tests PRIVATE OMNI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(server_tests PRIVATE omni::server omni::server_config omni::harness GTest::gtest_main GTest::gmock omni::warnings)
omni_include_root(server_tests tests/server/loopback_http.hpp)
gtest_discover_tests(server_tests)
# Replaces the global operator new: its own executable.
add_executable(server_no_allocation_tests vision_tick_allocation_test.cpp)
target_link_libraries(server_no_allocation_tests PRIVATE omni::server omni::harness GTest::gtest_main omni::warnings)
gtest_discover_tests(server_no_allocation_tests)

# SSL protocols (issue #14). The tests decode with their own schema (ssl_wire/), compiled
# here, so that what omniteam sends is read without omniteam's proto/ssl/ definitions.
set(ssl_wire_out ${PROJECT_BINARY_DIR}/generated/tests/server/ssl_wire)
set(ssl_wire_sources)
foreach(stem vision_wire referee_wire simulation_wire grsim_wire sync_wire)
  add_custom_command(
    OUTPUT ${ssl_wire_out}/${stem}.pb.cc ${ssl_wire_out}/${stem}.pb.h
    COMMAND protobuf::protoc --cpp_out=${PROJECT_BINARY_DIR}/generated -I ${PROJECT_SOURCE_DIR}
            ${CMAKE_CURRENT_SOURCE_DIR}/ssl_wire/${stem}.proto
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ssl_wire/${stem}.proto protobuf::protoc
    COMMENT "protoc tests/server/ssl_wire/${stem}.proto"
    VERBATIM)
  list(APPEND ssl_wire_sources ${ssl_wire_out}/${stem}.pb.cc)
endforeach()
set_source_files_properties(${ssl_wire_sources} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
add_library(ssl_wire_test_schema STATIC ${ssl_wire_sources})
target_include_directories(ssl_wire_test_schema PUBLIC ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(ssl_wire_test_schema PUBLIC protobuf::libprotobuf)
add_executable(ssl_tests ssl_vision_test.cpp ssl_referee_test.cpp ssl_external_team_test.cpp ssl_simulation_control_test.cpp ssl_grsim_test.cpp ssl_synchronous_test.cpp)
target_link_libraries(ssl_tests PRIVATE omni::server omni::server_config omni::harness ssl_wire_test_schema GTest::gtest_main
                                        omni::warnings)
# The external team's test runs a whole match (omniteam, its server and agents) as the team's outside software would.
target_compile_definitions(ssl_tests PRIVATE OMNITEAM="$<TARGET_FILE:omniteam>")
add_dependencies(ssl_tests omniteam omniteam-server omniteam-agent)
omni_include_root(ssl_tests tests/server/ssl_test_peer.hpp)
gtest_discover_tests(ssl_tests)
