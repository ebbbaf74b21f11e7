#include "core/checks.hpp"

#include <cmath>
#include <cstdio>

namespace omni {

std::string number_text(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

namespace {

Error complaint(const char* owner, const char* name, double value, const char* requirement) {
  char message[240];
  std::snprintf(message, sizeof message, "%s: %s = %g, must be a finite number %s", owner, name, value, requirement);
  return Error{message};
}

}  // namespace

Status require_positive(const char* owner, const char* name, double value) {
  if (!std::isfinite(value) || value <= 0.0) return complaint(owner, name, value, "> 0");
  return Status::success();
}

Status require_non_negative(const char* owner, const char* name, double value) {
  if (!std::isfinite(value) || value < 0.0) return complaint(owner, name, value, ">= 0");
  return Status::success();
}

}  // namespace omni
