# Integration tests over real processes and real UDP on loopback.
add_executable(integration_tests agent_processes_test.cpp chaos_test.cpp config_match_test.cpp hostile_files_test.cpp launcher_safety_test.cpp live_view_test.cpp match_test.cpp replay_test.cpp soak_test.cpp)
target_link_libraries(integration_tests PRIVATE omni::server omni::harness omni::replay omni::process ZLIB::ZLIB GTest::gtest_main GTest::gmock nlohmann_json::nlohmann_json omni::warnings)
target_compile_definitions(integration_tests PRIVATE OMNI_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                     OMNITEAM_SERVER="$<TARGET_FILE:omniteam-server>"
                                                     OMNITEAM_AGENT="$<TARGET_FILE:omniteam-agent>"
                                                     OMNI_STATIC_AGENT=$<BOOL:${OMNI_STATIC_AGENT}>
                                                     OMNITEAM="$<TARGET_FILE:omniteam>"
                                                     EXAMPLE_STRATEGY="${OMNI_EXAMPLE_STRATEGY}"
                                                     WRONG_ABI_PLUGIN="$<TARGET_FILE:wrong_abi_plugin>"
                                                     CRASH_PLUGIN="$<TARGET_FILE:misbehaving_crash_plugin>"
                                                     ABORT_PLUGIN="$<TARGET_FILE:misbehaving_abort_plugin>"
                                                     HANG_PLUGIN="$<TARGET_FILE:misbehaving_hang_plugin>"
                                                     HOARD_PLUGIN="$<TARGET_FILE:misbehaving_hoard_plugin>"
                                                     SNOOP_PLUGIN="$<TARGET_FILE:misbehaving_snoop_plugin>")
# The live view's steering goes through the same loopback HTTP helper as its server's tests,
# and a free UDP port comes from the SSL tests' peer.
omni_include_root(integration_tests tests/server/loopback_http.hpp tests/server/ssl_test_peer.hpp)
add_dependencies(integration_tests omniteam-server omniteam-agent omniteam example_strategy wrong_abi_plugin
                 misbehaving_crash_plugin misbehaving_abort_plugin misbehaving_hang_plugin misbehaving_hoard_plugin misbehaving_snoop_plugin)
# These start processes and run seconds of wall time: one at a time, each bounded.
gtest_discover_tests(integration_tests PROPERTIES RUN_SERIAL TRUE TIMEOUT 240)
