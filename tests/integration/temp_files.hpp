#pragma once
// Files the integration tests write: a path in the temporary directory unique to this test
// process (each test runs in its own), and a JSON file read back (null if it does not parse).

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

namespace omni::testing_support {

inline std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("omniteam_" + std::to_string(::getpid()) + "_" + name)).string();
}

inline nlohmann::json read_json(const std::string& path) {
  std::ifstream file(path);
  std::stringstream content;
  content << file.rdbuf();
  return nlohmann::json::parse(content.str(), nullptr, false);
}

}  // namespace omni::testing_support
