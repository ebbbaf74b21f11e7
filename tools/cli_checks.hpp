#pragma once
// Command-line numbers, checked as a user would expect (issue #10, defect 11): the whole
// string must be the number, it must be finite and in range, and an error is one line
// naming the option and the value. Used by every executable's main (header-only: CLI11 is
// header-only too).

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>

#include <unistd.h>

#include <CLI/CLI.hpp>

namespace omni::tools {

/// A finite number in [low, high] (in (low, high] with low_open), written as a whole.
inline CLI::Validator finite_number(double low, double high, bool low_open = false) {
  char description[96];
  std::snprintf(description, sizeof description, "a finite number in %s%g, %g]", low_open ? "(" : "[", low, high);
  const std::string text = description;
  return CLI::Validator(
      [low, high, low_open, text](std::string& input) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double value = std::strtod(input.c_str(), &end);
        const bool whole = !input.empty() && end != nullptr && *end == '\0' && errno == 0;
        const bool in_range = std::isfinite(value) && (low_open ? value > low : value >= low) && value <= high;
        if (!whole || !in_range) return "'" + input + "' is not " + text;
        return {};
      },
      text);
}

/// A whole number 0 … 2⁶⁴ − 1, digits only (no sign, no wrap-around).
inline CLI::Validator whole_u64() {
  return CLI::Validator(
      [](std::string& input) -> std::string {
        const bool digits = !input.empty() && input.size() <= 20 && input.find_first_not_of("0123456789") == std::string::npos;
        errno = 0;
        if (digits) (void)std::strtoull(input.c_str(), nullptr, 10);
        if (!digits || errno == ERANGE) return "'" + input + "' is not a whole number 0 … 18446744073709551615";
        return {};
      },
      "a whole number 0 … 2^64 - 1");
}

/// Why a result could not be written to `path` later ("" if it can): its folder must
/// exist and be writable, and the file, if there, writable. Checked before a match starts,
/// so that a match is never played for a summary that cannot be kept.
inline std::string unwritable_file_problem(const std::string& path) {
  const std::string::size_type slash = path.rfind('/');
  const std::string folder = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  if (::access(folder.c_str(), W_OK) != 0) return "cannot write " + path + ": " + folder + ": " + std::strerror(errno);
  if (::access(path.c_str(), F_OK) == 0 && ::access(path.c_str(), W_OK) != 0) {
    return "cannot write " + path + ": " + std::strerror(errno);
  }
  return {};
}

/// Parses argv; on a parse error prints one line "<program>: <what>" and returns 1 in
/// *exit_code (help: printed, 0). Returns true if the program should go on.
inline bool parse_command_line(CLI::App& app, int argc, char** argv, const char* program, int* exit_code) {
  try {
    app.parse(argc, argv);
    return true;
  } catch (const CLI::CallForHelp& help) {
    *exit_code = app.exit(help);
  } catch (const CLI::CallForAllHelp& help) {
    *exit_code = app.exit(help);
  } catch (const CLI::ParseError& error) {
    std::cerr << program << ": " << error.what() << "\n";
    *exit_code = 1;
  }
  return false;
}

}  // namespace omni::tools
