#pragma once
// The command line of every omniteam program: the parser, and the number checks every option
// goes through (issue #10, defect 11: the whole string must be the number, it must be
// finite and in range, and an error is one line naming the option and the value).
//
// The parser is CLI11 behind a small interface of the calls omniteam makes, compiled once
// (cli_checks.cpp, library omni::cli): CLI11 2.1 is header-only and builds its validators
// as namespace-scope objects, so every file that included it paid 6 s of compile time at
// -O3 and 11–21 s under the sanitizers; a dozen did, in each of four builds. The calls are
// CLI11's (range and is_member are its Range and IsMember), with its behaviour: the same
// help, the same error messages.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace omni::cli {

/// A check of an option's value as written: "" if it is good, else why not (one line).
/// `description` is what --help shows after the option's type.
class Validator {
 public:
  Validator(std::function<std::string(std::string&)> check, std::string description)
      : check_(std::move(check)), description_(std::move(description)) {}
  std::string operator()(std::string& input) const { return check_(input); }
  const std::string& description() const { return description_; }

 private:
  std::function<std::string(std::string&)> check_;
  std::string description_;
};

/// CLI11's Range and IsMember: a number in [low, high], a value of the set.
Validator range(int low, int high);
Validator range(double low, double high);
Validator is_member(std::initializer_list<std::string> values);
Validator is_member(std::initializer_list<int> values);

/// One option of an App (owned by it). Each call returns the option, as CLI11's do.
class Option {
 public:
  Option* check(const Validator& validator);
  /// --help shows the value the variable holds now as the default.
  Option* capture_default_str();
  Option* required();
  /// Taken from this environment variable when not on the command line.
  Option* envname(const std::string& variable);
  /// "" hides the option from --help.
  Option* group(const std::string& name);
  /// A list option also splits each value at `separator`.
  Option* delimiter(char separator);
  /// How many times it was given.
  std::size_t count() const;

  explicit Option(CLI::Option* option) : option_(option) {}  // made by App::add_option, add_flag

 private:
  CLI::Option* option_;
};

/// A program's command line or one of its sub-commands.
class App {
 public:
  explicit App(const std::string& description = "");
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  /// An option ("--name") or a positional ("name") that sets `value`. T is one of the types
  /// instantiated in cli_checks.cpp (int, std::uint32_t, std::uint64_t, double, std::string,
  /// and lists of int, double and std::string).
  template <typename T>
  Option* add_option(const std::string& name, T& value, const std::string& help = "");
  Option* add_flag(const std::string& name, bool& value, const std::string& help = "");
  /// A sub-command (owned by this App).
  App* add_subcommand(const std::string& name, const std::string& description);
  App* require_subcommand(int count);
  /// Run after a successful parse, when this sub-command was given.
  App* callback(std::function<void()> run);
  std::vector<std::string> subcommand_names() const;
  /// How many times the option `name` was given.
  std::size_t count(const std::string& name) const;

  /// Parses argv; on a parse error prints one line "<program>: <what>" and returns false
  /// with 1 in *exit_code (--help: printed, 0). True if the program should go on.
  bool parse(int argc, char** argv, const char* program, int* exit_code);

 private:
  explicit App(CLI::App* sub_command);

  std::unique_ptr<CLI::App> owned_;
  CLI::App* app_;
  std::deque<Option> options_;
  std::deque<std::unique_ptr<App>> sub_commands_;
};

extern template Option* App::add_option(const std::string&, int&, const std::string&);
extern template Option* App::add_option(const std::string&, std::uint32_t&, const std::string&);
extern template Option* App::add_option(const std::string&, std::uint64_t&, const std::string&);
extern template Option* App::add_option(const std::string&, double&, const std::string&);
extern template Option* App::add_option(const std::string&, std::string&, const std::string&);
extern template Option* App::add_option(const std::string&, std::vector<int>&, const std::string&);
extern template Option* App::add_option(const std::string&, std::vector<double>&, const std::string&);
extern template Option* App::add_option(const std::string&, std::vector<std::string>&, const std::string&);

}  // namespace omni::cli

namespace omni::tools {

/// A finite number in [low, high] (in (low, high] with low_open), written as a whole.
cli::Validator finite_number(double low, double high, bool low_open = false);

/// A whole number 0 … 2⁶⁴ − 1, digits only (no sign, no wrap-around).
cli::Validator whole_u64();

/// Why a result could not be written to `path` later ("" if it can): its folder must
/// exist and be writable, and the file, if there, writable. Checked before a match starts,
/// so that a match is never played for a summary that cannot be kept.
std::string unwritable_file_problem(const std::string& path);

}  // namespace omni::tools
