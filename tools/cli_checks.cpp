// The only translation unit that includes CLI11 (cli_checks.hpp says why).
#include "tools/cli_checks.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include <unistd.h>

#include <CLI/CLI.hpp>

namespace omni::cli {
namespace {

// A CLI11 validator as ours: its check and its description, unchanged.
Validator from_cli11(const CLI::Validator& validator) {
  return Validator([validator](std::string& input) { return validator(input); }, validator.get_description());
}

}  // namespace

Validator range(int low, int high) { return from_cli11(CLI::Range(low, high)); }
Validator range(double low, double high) { return from_cli11(CLI::Range(low, high)); }
Validator is_member(std::initializer_list<std::string> values) { return from_cli11(CLI::IsMember(std::vector<std::string>(values))); }
Validator is_member(std::initializer_list<int> values) { return from_cli11(CLI::IsMember(std::vector<int>(values))); }

Option* Option::check(const Validator& validator) {
  option_->check(CLI::Validator([validator](std::string& input) { return validator(input); }, validator.description()));
  return this;
}

Option* Option::capture_default_str() {
  option_->capture_default_str();
  return this;
}

Option* Option::required() {
  option_->required();
  return this;
}

Option* Option::envname(const std::string& variable) {
  option_->envname(variable);
  return this;
}

Option* Option::group(const std::string& name) {
  option_->group(name);
  return this;
}

Option* Option::delimiter(char separator) {
  option_->delimiter(separator);
  return this;
}

std::size_t Option::count() const { return option_->count(); }

App::App(const std::string& description) : owned_(std::make_unique<CLI::App>(description)), app_(owned_.get()) {}

App::App(CLI::App* sub_command) : app_(sub_command) {}

App::~App() = default;

template <typename T>
Option* App::add_option(const std::string& name, T& value, const std::string& help) {
  return &options_.emplace_back(app_->add_option(name, value, help));
}

template Option* App::add_option(const std::string&, int&, const std::string&);
template Option* App::add_option(const std::string&, std::uint32_t&, const std::string&);
template Option* App::add_option(const std::string&, std::uint64_t&, const std::string&);
template Option* App::add_option(const std::string&, double&, const std::string&);
template Option* App::add_option(const std::string&, std::string&, const std::string&);
template Option* App::add_option(const std::string&, std::vector<int>&, const std::string&);
template Option* App::add_option(const std::string&, std::vector<double>&, const std::string&);
template Option* App::add_option(const std::string&, std::vector<std::string>&, const std::string&);

Option* App::add_flag(const std::string& name, bool& value, const std::string& help) {
  return &options_.emplace_back(app_->add_flag(name, value, help));
}

App* App::add_subcommand(const std::string& name, const std::string& description) {
  sub_commands_.push_back(std::unique_ptr<App>(new App(app_->add_subcommand(name, description))));
  return sub_commands_.back().get();
}

App* App::require_subcommand(int count) {
  app_->require_subcommand(count);
  return this;
}

App* App::callback(std::function<void()> run) {
  app_->callback(std::move(run));
  return this;
}

std::vector<std::string> App::subcommand_names() const {
  std::vector<std::string> names;
  for (const CLI::App* command : app_->get_subcommands([](CLI::App*) { return true; })) names.push_back(command->get_name());
  return names;
}

std::size_t App::count(const std::string& name) const { return app_->count(name); }

bool App::parse(int argc, char** argv, const char* program, int* exit_code) {
  try {
    app_->parse(argc, argv);
    return true;
  } catch (const CLI::CallForHelp& help) {
    *exit_code = app_->exit(help);
  } catch (const CLI::CallForAllHelp& help) {
    *exit_code = app_->exit(help);
  } catch (const CLI::ParseError& error) {
    std::cerr << program << ": " << error.what() << "\n";
    *exit_code = 1;
  }
  return false;
}

}  // namespace omni::cli

namespace omni::tools {

cli::Validator finite_number(double low, double high, bool low_open) {
  char description[96];
  std::snprintf(description, sizeof description, "a finite number in %s%g, %g]", low_open ? "(" : "[", low, high);
  const std::string text = description;
  return cli::Validator(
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

cli::Validator whole_u64() {
  return cli::Validator(
      [](std::string& input) -> std::string {
        const bool digits = !input.empty() && input.size() <= 20 && input.find_first_not_of("0123456789") == std::string::npos;
        errno = 0;
        if (digits) (void)std::strtoull(input.c_str(), nullptr, 10);
        if (!digits || errno == ERANGE) return "'" + input + "' is not a whole number 0 … 18446744073709551615";
        return {};
      },
      "a whole number 0 … 2^64 - 1");
}

std::string unwritable_file_problem(const std::string& path) {
  const std::string::size_type slash = path.rfind('/');
  const std::string folder = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  if (::access(folder.c_str(), W_OK) != 0) return "cannot write " + path + ": " + folder + ": " + std::strerror(errno);
  if (::access(path.c_str(), F_OK) == 0 && ::access(path.c_str(), W_OK) != 0) {
    return "cannot write " + path + ": " + std::strerror(errno);
  }
  return {};
}

}  // namespace omni::tools
