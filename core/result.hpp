#pragma once
// A small Result<T> for errors from outside input (STYLE.md §11): a value or an
// error message that says what was wrong and where. std::expected does not build
// with clang 14 here, so this is ours. It lives in omni::core, which every omniteam
// library links and which depends on the standard library alone.

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace omni {

/// What went wrong, in words a user can act on (names the offending value).
struct Error {
  std::string message;
};

/// Either a T or an Error. Check ok() before value(); value() on an error is a
/// programmer's mistake and asserts.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  Result(Error error) : state_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return std::holds_alternative<T>(state_); }
  explicit operator bool() const { return ok(); }

  const T& value() const& {
    assert(ok());
    return std::get<T>(state_);
  }
  T& value() & {
    assert(ok());
    return std::get<T>(state_);
  }
  T&& value() && {
    assert(ok());
    return std::get<T>(std::move(state_));
  }
  const Error& error() const {
    assert(!ok());
    return std::get<Error>(state_);
  }

 private:
  std::variant<T, Error> state_;
};

/// Success or an Error, for checks that produce no value (validate()).
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT(google-explicit-constructor)

  static Status success() { return {}; }

  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const Error& error() const {
    assert(!ok_);
    return error_;
  }

 private:
  Error error_;
  bool ok_ = true;
};

}  // namespace omni
