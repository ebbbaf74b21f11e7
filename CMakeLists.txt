cmake_minimum_required(VERSION 3.25)
project(omniteam VERSION 0.1.0 LANGUAGES CXX)

# omniteam: a team server for omni-wheel robot soccer. One library per folder
# (DESIGN.md); executables are thin main.cpp files. Every dependency is a Debian 12
# package found with find_package — nothing is downloaded or vendored (./setup.sh).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# All executables side by side in build/<preset>/bin: `omniteam match` starts the server
# and agent binaries from its own directory.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(DEFINED ENV{CI})
  set(omni_werror_default ON)
else()
  set(omni_werror_default OFF)
endif()
option(OMNI_WARNINGS_AS_ERRORS "Treat compiler warnings as errors (on by default when CI is set)" ${omni_werror_default})
option(OMNI_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(OMNI_BUILD_BENCHMARKS "Build the Google Benchmark programs under bench/" ON)
option(OMNI_FUZZ "Build the libFuzzer targets under tests/fuzz (clang only)" OFF)
option(OMNI_TSAN "Build everything with ThreadSanitizer" OFF)

if(OMNI_SANITIZE)
  # AddressSanitizer is global on purpose (STYLE.md §20): it must instrument every target
  # alike, or it reports false container overflows across library boundaries.
  # UndefinedBehaviorSanitizer checks each expression where it is compiled: it instruments
  # the code under test — every library and program — and tests/CMakeLists.txt leaves it
  # out of the test programs' own files, where it tripled their compile time for checks of
  # GoogleTest's templates (integration_tests: 31 s with ASan alone, 62 s with both).
  # Its checks of memory access — null, alignment, object-size, pointer-overflow — are left
  # to AddressSanitizer here (every access to memory not the object's fails there) and to
  # the fuzz build, which keeps all of UndefinedBehaviorSanitizer over every decoder of
  # outside input: together they were a third of this build's compile time (kinematics
  # 30 s → 19 s). The rest — signed overflow, shifts, division by zero, bool and enum
  # values, vptr, bounds, return, unreachable, builtins — checks every library and program.
  add_compile_options(-fsanitize=address -fsanitize=undefined
                      -fno-sanitize=null,alignment,object-size,pointer-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(OMNI_TSAN)
  # Global on purpose (STYLE.md §20): a race is seen only where both sides are instrumented.
  # GCC warns (-Wtsan) that ThreadSanitizer does not model atomic_thread_fence, which
  # standalone Asio's handlers use: that can only hide a race, never invent one.
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer $<$<CXX_COMPILER_ID:GNU>:-Wno-tsan>)
  add_link_options(-fsanitize=thread)
endif()

if(OMNI_FUZZ)
  # Global on purpose (STYLE.md §20): coverage instrumentation and the sanitizers must
  # reach every library the fuzz targets exercise.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# One interface target carries the warning set; every omniteam target links it.
add_library(omni_warnings INTERFACE)
target_compile_options(omni_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                               -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wconversion
                                               -Wno-sign-conversion)
# GCC 12 reports -Wmaybe-uninitialized inside Eigen's fixed-capacity (max-size) matrices
# and -Wrestrict inside libstdc++'s own string code: both are known false positives
# of that compiler, not findings in our code. Clang keeps both checks.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(omni_warnings INTERFACE -Wno-maybe-uninitialized -Wno-restrict)
  # In a unity batch a .cpp file is no longer the main file, so GCC takes its file-local
  # types used in its own classes for a header's (world.cpp's Impl): not an ODR risk here.
  if(CMAKE_UNITY_BUILD)
    target_compile_options(omni_warnings INTERFACE -Wno-subobject-linkage)
  endif()
endif()
if(OMNI_WARNINGS_AS_ERRORS)
  target_compile_options(omni_warnings INTERFACE -Werror)
endif()
add_library(omni::warnings ALIAS omni_warnings)

# Code generation that leaves every result as it was: math functions need not set errno
# (nothing here reads it, so sqrt is one instruction), floating point never traps (no
# trap is enabled), and calls into the shared libraries (Box2D, libm, protobuf) go through
# the GOT without a PLT stub. Rounding, contraction and the order of operations are
# untouched: the pinned state hashes, motion_bench and fault_campaign are byte for byte the
# same with and without. Measured (issue #16, in-process matches, old and new binaries
# alternating on one core): 6 v 6 +3.2 %, 11 v 11 +3.3 %. Every omniteam target links
# omni::warnings, which carries it; the generated protobuf code links it itself.
add_library(omni_codegen INTERFACE)
add_library(omni::codegen ALIAS omni_codegen)
target_compile_options(omni_codegen INTERFACE -fno-math-errno -fno-trapping-math -fno-plt)
target_link_libraries(omni_warnings INTERFACE omni::codegen)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(box2d 2.4 REQUIRED)
find_package(Protobuf REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
# libsodium (Debian's libsodium-dev) authenticates the agent link; it ships a pkg-config file.
find_package(PkgConfig REQUIRED)
pkg_check_modules(sodium REQUIRED IMPORTED_TARGET libsodium)

# omniteam-agent is linked as one static position-independent executable (issue #16): a
# match runs one agent process per robot, each woken by every control tick's datagram to
# caches the other agents have emptied, so what a tick touches is paid for at every
# wake-up. With protobuf, libsodium, libstdc++, libm and libc in one image instead of
# seven shared objects (no PLT or GOT hops between them, one image's relocated data instead
# of seven), `link_bench --robots 22` ran 3.77–3.96× real time against 3.59–3.62× (0.44
# CPU-s per sim-s against 0.48); see README "Benchmarks", "One static agent image". Debian's static archives
# (libprotobuf-dev, libsodium-dev, zlib1g-dev, libc6-dev, libstdc++-12-dev) are linked;
# nothing else changes. A target links them when its property OMNI_STATIC_LINK is on
# (omni::proto chooses by it). The sanitizer builds cannot link statically: off there.
if(OMNI_SANITIZE OR OMNI_TSAN OR OMNI_FUZZ)
  set(omni_static_agent_default OFF)
else()
  set(omni_static_agent_default ON)
endif()
option(OMNI_STATIC_AGENT "Link omniteam-agent statically (-static-pie) with Debian's static archives" ${omni_static_agent_default})
if(OMNI_STATIC_AGENT)
  foreach(lib protobuf sodium z)
    find_library(OMNI_STATIC_LIB_${lib} NAMES lib${lib}.a)
    if(NOT OMNI_STATIC_LIB_${lib})
      message(FATAL_ERROR "OMNI_STATIC_AGENT: lib${lib}.a not found (it comes with the -dev package ./setup.sh installs); "
                          "install it, or configure with -DOMNI_STATIC_AGENT=OFF to link omniteam-agent dynamically")
    endif()
  endforeach()
  add_library(omni_static_z STATIC IMPORTED)
  set_target_properties(omni_static_z PROPERTIES IMPORTED_LOCATION ${OMNI_STATIC_LIB_z})
  add_library(omni_static_protobuf STATIC IMPORTED)
  set_target_properties(omni_static_protobuf PROPERTIES IMPORTED_LOCATION ${OMNI_STATIC_LIB_protobuf}
    INTERFACE_INCLUDE_DIRECTORIES "$<TARGET_PROPERTY:protobuf::libprotobuf,INTERFACE_INCLUDE_DIRECTORIES>"
    INTERFACE_LINK_LIBRARIES "omni_static_z;Threads::Threads")
  add_library(omni_static_sodium STATIC IMPORTED)
  set_target_properties(omni_static_sodium PROPERTIES IMPORTED_LOCATION ${OMNI_STATIC_LIB_sodium}
    INTERFACE_INCLUDE_DIRECTORIES "${sodium_INCLUDE_DIRS}" INTERFACE_LINK_LIBRARIES Threads::Threads)
  set(omni_protobuf_link "$<IF:$<BOOL:$<TARGET_PROPERTY:OMNI_STATIC_LINK>>,omni_static_protobuf,protobuf::libprotobuf>")
  set(omni_sodium_link "$<IF:$<BOOL:$<TARGET_PROPERTY:OMNI_STATIC_LINK>>,omni_static_sodium,PkgConfig::sodium>")
else()
  set(omni_protobuf_link protobuf::libprotobuf)
  set(omni_sodium_link PkgConfig::sodium)
endif()
# Standalone Asio (Debian's libasio-dev) is header-only and has no CMake package.
find_path(ASIO_INCLUDE_DIR asio.hpp REQUIRED)
add_library(omni_asio INTERFACE)
target_include_directories(omni_asio SYSTEM INTERFACE ${ASIO_INCLUDE_DIR})
target_compile_definitions(omni_asio INTERFACE ASIO_STANDALONE ASIO_NO_DEPRECATED)
target_link_libraries(omni_asio INTERFACE Threads::Threads)
add_library(omni::asio ALIAS omni_asio)

# omni_include_root(<target> <path>...): the target's public include root holds exactly
# these paths of the source tree (folders or single headers), as symbolic links under
# build/<preset>/include_roots/<target>. Includes are written from the repository root
# ("field/world.hpp"), but a file can include only what its target links: the compiler
# holds the layering, and tools/check_layering.sh holds it to docs/architecture.md.
function(omni_include_root target)
  set(root ${PROJECT_BINARY_DIR}/include_roots/${target})
  # Rebuilt at every configure (REMOVE_RECURSE removes the links, never what they point to).
  file(REMOVE_RECURSE ${root})
  foreach(path IN LISTS ARGN)
    if(NOT EXISTS ${PROJECT_SOURCE_DIR}/${path})
      message(FATAL_ERROR "omni_include_root(${target}): no ${path} in the source tree")
    endif()
    get_filename_component(parent ${root}/${path} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${path} ${root}/${path} SYMBOLIC)
  endforeach()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE ${root})
  elseif(type MATCHES "LIBRARY")
    target_include_directories(${target} PUBLIC ${root})
  else()
    target_include_directories(${target} PRIVATE ${root})
  endif()
endfunction()

include(GNUInstallDirs)
add_subdirectory(core)
add_subdirectory(kinematics)
add_subdirectory(proto)
add_subdirectory(field)
add_subdirectory(robot_agent)
add_subdirectory(strategy)
add_subdirectory(replay)
add_subdirectory(server)
add_subdirectory(tools)

# `cmake --install`: the programs (omniteam finds its server and agent next to itself), the
# plug-in header and the CMake package (find_package(omniteam) → omniteam::strategy_plugin).
# The libraries inside the programs are static and not installed: the plug-in ABI is the
# one interface meant for code outside this tree.
install(TARGETS omniteam omniteam-server omniteam-agent omniteam-strategy-host RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/omniteamConfig.cmake.in ${PROJECT_BINARY_DIR}/omniteamConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/omniteam)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/omniteamConfigVersion.cmake VERSION ${PROJECT_VERSION}
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/omniteamConfig.cmake ${PROJECT_BINARY_DIR}/omniteamConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/omniteam)
install(EXPORT omniteamTargets NAMESPACE omniteam:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/omniteam)

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(OMNI_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(OMNI_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
  # The benchmarks' own machinery that a figure depends on (the bare exchange probe).
  if(BUILD_TESTING)
    add_subdirectory(tests/bench)
  endif()
endif()
