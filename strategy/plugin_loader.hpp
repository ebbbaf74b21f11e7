#pragma once
// External strategies: a shared library with the versioned C entry point of
// strategy/include/omniteam/strategy_plugin.h, wrapped as a Strategy.

#include <memory>
#include <string>

#include "core/result.hpp"
#include "strategy/strategy.hpp"

namespace omni::strategy {

/// Loads the library at path (dlopen) and checks its entry point and ABI version. Errors:
/// cannot be opened (dlerror's reason), no entry point, wrong ABI version, create failed.
Result<std::unique_ptr<Strategy>> load_plugin(const std::string& path);

/// True if `name_or_path` names a plug-in library (it contains '/' or ends in ".so")
/// rather than a built-in strategy.
bool is_plugin_path(const std::string& name_or_path);

/// A built-in name or, if it contains '/' or ends in ".so", a plug-in path — started in
/// its own process (process_strategy.hpp), never loaded into the caller.
Result<std::unique_ptr<Strategy>> make_strategy(const std::string& name_or_path);

}  // namespace omni::strategy
