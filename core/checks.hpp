#pragma once
// The checks every config struct makes of its numbers, with the one wording users see:
// "<owner>: <name> = <value>, must be a finite number > 0".

#include "core/result.hpp"

namespace omni {

Status require_positive(const char* owner, const char* name, double value);
Status require_non_negative(const char* owner, const char* name, double value);

}  // namespace omni
