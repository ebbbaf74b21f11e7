# Child processes for launchers, benchmarks and tests (safe signalling, private output
# files, parent-death signal): its own small library, so tests link it without the tools.
add_library(omni_process child_process.cpp)
add_library(omni::process ALIAS omni_process)
omni_include_root(omni_process tools/child_process.hpp)
target_link_libraries(omni_process PRIVATE omni::warnings)

# The command line of every program: CLI11 behind a small interface, compiled here once
# (it is header-only, and costly in every file that includes it), and the number checks.
add_library(omni_cli cli_checks.cpp)
add_library(omni::cli ALIAS omni_cli)
omni_include_root(omni_cli tools/cli_checks.hpp)
target_link_libraries(omni_cli PRIVATE CLI11::CLI11 omni::warnings)

# The `omniteam` front end: a library of sub-commands and the function that parses the
# command line (front_end.cpp), and a main.cpp of one line.
add_library(omni_tools
  front_end.cpp
  config_command.cpp
  layout_command.cpp
  layout_report.cpp
  match_command.cpp
  replay_command.cpp
)
add_library(omni::tools ALIAS omni_tools)
omni_include_root(omni_tools tools/front_end.hpp tools/config_command.hpp tools/layout_command.hpp tools/layout_report.hpp tools/match_command.hpp tools/replay_command.hpp)
target_link_libraries(omni_tools PUBLIC omni::kinematics omni::replay omni::server_config omni::cli nlohmann_json::nlohmann_json PRIVATE omni::process omni::warnings)

add_executable(omniteam main.cpp)
target_link_libraries(omniteam PRIVATE omni::tools omni::warnings)
# `omniteam match` starts these from its own directory.
add_dependencies(omniteam omniteam-server omniteam-agent)
