#pragma once
/// @file
/// Generic access to a plant's parameter struct through its `info()` table: validation,
/// setting a field by name, listing names.

#include <cmath>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>

#include "plantkit/format.hpp"
#include "plantkit/plant.hpp"

namespace plantkit {

/// Text of a bound for messages: "> 0", ">= 0".
constexpr std::string_view to_string(Bound b) { return b == Bound::positive ? "> 0" : ">= 0"; }

/// Throws std::invalid_argument unless every field of `p` is finite, not subnormal, and within its bound.
/// The message names the plant, the parameter, its value and what is allowed.
/// @param plant name used in the message, for instance "cart_pendulum".
template <class Params>
void validate_parameters(const Params& p, std::string_view plant) {
  for (const auto& info : Params::info()) {
    const double v = p.*info.member;
    const bool ok = std::isfinite(v) && (info.bound == Bound::positive ? v > 0.0 : v >= 0.0);
    if (ok && v != 0.0 && v < std::numeric_limits<double>::min()) {
      throw std::invalid_argument(std::string(plant) + " parameter " + std::string(info.name) + " (" +
                                  std::string(info.description) + ") = " + format_double(v) +
                                  " is subnormal (below 2.2250738585072014e-308): it underflows; use " +
                                  (info.bound == Bound::positive ? "a normal value" : "0 or a normal value") +
                                  " [" + std::string(info.unit) + "]");
    }
    if (!ok) {
      throw std::invalid_argument(std::string(plant) + " parameter " + std::string(info.name) +
                                  " (" + std::string(info.description) + ") = " +
                                  format_double(v) + " is not allowed: it must be finite and " +
                                  std::string(to_string(info.bound)) + " [" +
                                  std::string(info.unit) + "]");
    }
  }
}

/// Throws std::invalid_argument unless `value`, a coefficient the plant derives from its parameters,
/// is finite and, if `nonzero`, not 0 or subnormal: the message names the expression and the
/// parameters it comes from, e.g. "dc_motor parameters b = 1e+10, J = 1e-300: b / J = inf overflows".
template <class Params>
void require_derived(double value, bool nonzero, std::string_view expression, const Params& p,
                     std::initializer_list<std::string_view> involved, std::string_view plant) {
  const bool overflow = !std::isfinite(value);
  const bool underflow = nonzero && !overflow && std::abs(value) < std::numeric_limits<double>::min();
  if (!overflow && !underflow) return;
  std::string values;
  for (std::string_view n : involved) {
    for (const auto& info : Params::info()) {
      if (info.name == n) values += (values.empty() ? "" : ", ") + std::string(n) + " = " + format_double(p.*info.member);
    }
  }
  throw std::invalid_argument(std::string(plant) + " parameters " + values + ": " + std::string(expression) + " = " +
                              format_double(value) + (overflow ? " overflows" : " underflows") +
                              " in double precision; the model cannot be computed with these values");
}

/// Comma-separated list of the parameter names of Params: "M, m, l, g".
template <class Params>
std::string parameter_names() {
  std::string out;
  for (const auto& info : Params::info()) {
    if (!out.empty()) out += ", ";
    out += info.name;
  }
  return out;
}

/// Sets the field called `name` to `value` (not validated here: construct the plant to check).
/// @throws std::invalid_argument if Params has no field of that name; the message lists the names.
template <class Params>
void set_parameter(Params& p, std::string_view name, double value, std::string_view plant) {
  for (const auto& info : Params::info()) {
    if (info.name == name) {
      p.*info.member = value;
      return;
    }
  }
  throw std::invalid_argument("unknown parameter '" + std::string(name) + "' for " +
                              std::string(plant) + "; known parameters: " +
                              parameter_names<Params>());
}

}  // namespace plantkit
