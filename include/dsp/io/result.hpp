// A value-or-error type for readers: I/O failures are expected outcomes, returned as values.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace dsp::io {

/// Holds either a T or a one-line error message (which names the file and the problem).
template <class T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  static Result failure(std::string message) {
    Result r;
    r.error_ = std::move(message);
    return r;
  }

  [[nodiscard]] bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  /// Throws std::logic_error when !ok() (a programmer error).
  [[nodiscard]] T& value() {
    if (!value_)
      throw std::logic_error("dsp::io::Result::value() on an error: " + error_);
    return *value_;
  }
  [[nodiscard]] const T& value() const {
    if (!value_)
      throw std::logic_error("dsp::io::Result::value() on an error: " + error_);
    return *value_;
  }
  /// Empty when ok().
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  Result() = default;
  std::optional<T> value_;
  std::string error_;
};

}  // namespace dsp::io
