// User-input errors of the plug-in: one exception type whose message names the function,
// the parameter, its value and, where there is one, the fix.
#pragma once

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ale {

/// Thrown for invalid user input (bad dimensions, materials, options, states).
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Thrown when a computation cannot proceed (non-finite values, inverted element, ...).
class ComputationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
inline std::string FormatValue(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}
}  // namespace detail

/// Throws InvalidArgument "<where>: <name> = <value> <requirement>" unless `ok`.
inline void ThrowIfNot(bool ok, const char* where, const char* name, double value, const char* requirement) {
  if (!ok) {
    throw InvalidArgument(std::string(where) + ": " + name + " = " + detail::FormatValue(value) + " " + requirement);
  }
}

/// Throws unless `value` is finite and > 0.
inline void ThrowIfNotPositive(const char* where, const char* name, double value) {
  ThrowIfNot(std::isfinite(value), where, name, value, "is not finite");
  ThrowIfNot(value > 0.0, where, name, value, "must be positive");
}

/// Throws unless `value` is finite.
inline void ThrowIfNotFinite(const char* where, const char* name, double value) {
  ThrowIfNot(std::isfinite(value), where, name, value, "is not finite");
}

}  // namespace ale
