# The test programs: UndefinedBehaviorSanitizer (OMNI_SANITIZE) checks the code under test,
# in the libraries and programs, not the test files themselves (top-level CMakeLists.txt);
# AddressSanitizer instruments everything.
if(OMNI_SANITIZE)
  get_property(options DIRECTORY PROPERTY COMPILE_OPTIONS)
  list(REMOVE_ITEM options -fsanitize=undefined -fno-sanitize-recover=undefined)
  set_property(DIRECTORY PROPERTY COMPILE_OPTIONS ${options})
endif()

add_subdirectory(core)
add_subdirectory(kinematics)
add_subdirectory(tools)
add_subdirectory(proto)
add_subdirectory(field)
add_subdirectory(robot_agent)
add_subdirectory(strategy)
add_subdirectory(server)
add_subdirectory(replay)
add_subdirectory(integration)

# The test programs' own code at -O1 in optimised builds and -O0 in the sanitizer builds
# (Debug, -O1 for the code under test): the code under test is in the libraries, built as
# the preset says (-O3 in release), so every result is the library's own; the test files —
# GoogleTest's and the JSON library's templates, mostly — compile in 40 % less time at -O1
# (integration_tests: 32 s → 20 s), and with AddressSanitizer in a third less at -O0
# (server_tests: 34 s → 22 s; the ASan tests took as long either way, 337 and 339 s).
# Later -O flags win over the build type's, and target options come after them.
foreach(dir core kinematics tools proto field robot_agent strategy server replay integration)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(target IN LISTS targets)
    get_target_property(type ${target} TYPE)
    if(type STREQUAL "EXECUTABLE")
      target_compile_options(${target} PRIVATE $<$<CONFIG:Release,RelWithDebInfo,MinSizeRel>:-O1> $<$<CONFIG:Debug>:-O0>)
    endif()
  endforeach()
endforeach()
