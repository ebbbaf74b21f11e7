add_executable(replay_format_tests log_format_test.cpp)
target_link_libraries(replay_format_tests PRIVATE omni::replay_format GTest::gtest_main GTest::gmock omni::warnings)
gtest_discover_tests(replay_format_tests)

add_executable(replay_tests match_log_test.cpp viewer_page_test.cpp)
target_link_libraries(replay_tests PRIVATE omni::replay omni::server omni::harness GTest::gtest_main GTest::gmock omni::warnings)
# A synchronous client over loopback UDP, with the SSL tests' peer.
omni_include_root(replay_tests tests/server/ssl_test_peer.hpp)
gtest_discover_tests(replay_tests PROPERTIES TIMEOUT 300)
