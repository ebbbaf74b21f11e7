add_executable(tools_tests layout_command_test.cpp command_line_values_test.cpp)
target_link_libraries(tools_tests PRIVATE omni::tools omni::process GTest::gtest_main GTest::gmock omni::warnings)
# The end-to-end tests run the real `omniteam` binary.
target_compile_definitions(tools_tests PRIVATE OMNITEAM_BINARY="$<TARGET_FILE:omniteam>")
add_dependencies(tools_tests omniteam)
gtest_discover_tests(tools_tests)

# The child-process library on its own, as it is built (tools/CMakeLists.txt): the
# ThreadSanitizer build runs these without compiling the front end and the programs.
add_executable(process_tests child_process_test.cpp)
target_link_libraries(process_tests PRIVATE omni::process GTest::gtest_main GTest::gmock omni::warnings)
gtest_discover_tests(process_tests)

# The include graph follows docs/architecture.md; and the check does fail on a tree that
# breaks its own table (the fixture: kinematics including field, a firmware test
# including the match).
add_test(NAME Layering.IncludesFollowDocsArchitecture COMMAND bash ${PROJECT_SOURCE_DIR}/tools/check_layering.sh ${PROJECT_SOURCE_DIR})
add_test(NAME Layering.AnIncludeAgainstTheTableFailsTheCheck
         COMMAND bash ${PROJECT_SOURCE_DIR}/tools/check_layering.sh ${CMAKE_CURRENT_SOURCE_DIR}/layering_fixture)
set_tests_properties(Layering.AnIncludeAgainstTheTableFailsTheCheck PROPERTIES
                     PASS_REGULAR_EXPRESSION "kinematics/lower.hpp:2: includes \"field/upper.hpp\": kinematics may not use field")
add_test(NAME Layering.AFirmwareTestThatIncludesTheMatchFailsTheCheck
         COMMAND bash ${PROJECT_SOURCE_DIR}/tools/check_layering.sh ${CMAKE_CURRENT_SOURCE_DIR}/layering_fixture)
set_tests_properties(Layering.AFirmwareTestThatIncludesTheMatchFailsTheCheck PROPERTIES
                     PASS_REGULAR_EXPRESSION "tests/robot_agent/agent_test.cpp:2: includes \"server/match/match.hpp\": tests/robot_agent may not use server/match")
# cmake --install, a plug-in built against the installed package, the installed omniteam
# playing it (not under the sanitizers: their programs need their runtimes' settings).
if(NOT OMNI_SANITIZE AND NOT OMNI_TSAN)
  add_test(NAME Install.APluginBuildsAgainstTheInstalledPackageAndTheInstalledOmniteamPlaysIt
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(Install.APluginBuildsAgainstTheInstalledPackageAndTheInstalledOmniteamPlaysIt PROPERTIES
                       PASS_REGULAR_EXPRESSION "install: OK" TIMEOUT 300)
endif()
