# Child processes for launchers, benchmarks and tests (safe signalling, private output
# files, parent-death signal): its own small library, so tests link it without the tools.
add_library(omni_process child_process.cpp)
add_library(omni::process ALIAS omni_process)
target_include_directories(omni_process PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omni_process PRIVATE omni::warnings)

# The `omniteam` front end: a library of sub-commands and a thin main.cpp.
add_library(omni_tools
  layout_command.cpp
  layout_report.cpp
  match_command.cpp
  replay_command.cpp
)
add_library(omni::tools ALIAS omni_tools)
target_link_libraries(omni_tools PUBLIC omni::kinematics omni::replay CLI11::CLI11 nlohmann_json::nlohmann_json PRIVATE omni::process omni::warnings)

add_executable(omniteam main.cpp)
target_link_libraries(omniteam PRIVATE omni::tools omni::warnings)
# `omniteam match` starts these from its own directory.
add_dependencies(omniteam omniteam-server omniteam-agent)
