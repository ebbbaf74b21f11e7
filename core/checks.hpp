#pragma once
// The checks every config struct makes of its numbers, with the one wording users see:
// "<owner>: <name> = <value>, must be a finite number > 0".

#include <string>

#include "core/result.hpp"

namespace omni {

/// A number for a message: at most 6 significant digits, no trailing zeros ("0.5", "1e-05",
/// "10"), where std::to_string would print "10.000000".
std::string number_text(double value);

Status require_positive(const char* owner, const char* name, double value);
Status require_non_negative(const char* owner, const char* name, double value);

}  // namespace omni
