#pragma once
// Built-in strategies, registered explicitly by name.

#include <memory>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "strategy/strategy.hpp"

namespace omni::strategy {

/// "idle", "formation", "basic".
std::vector<std::string> builtin_names();

/// A built-in by name. Errors: an unknown name, with the list of known ones.
Result<std::unique_ptr<Strategy>> make_builtin(const std::string& name);

}  // namespace omni::strategy
