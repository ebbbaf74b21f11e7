# The bare exchange probe: real forked processes over UDP on loopback, a few hundred ticks.
add_executable(bench_tests exchange_probe_test.cpp)
target_link_libraries(bench_tests PRIVATE omni::exchange_probe GTest::gtest_main omni::warnings)
gtest_discover_tests(bench_tests PROPERTIES RUN_SERIAL TRUE TIMEOUT 60)
