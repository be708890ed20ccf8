// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Command-line validators shared by the example programs (CLI11's NonNegativeNumber and
/// PositiveNumber let NaN through and print the whole range of a double in their messages).
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
#include <string>

namespace fishproj::examples {

/// A finite number strictly above `lo` (or at least `lo` with `inclusive`).
inline CLI::Validator finite_above(double lo, bool inclusive) {
  const std::string bound = (inclusive ? ">= " : "> ") + CLI::detail::to_string(lo);
  return CLI::Validator(
      [lo, inclusive, bound](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        const bool number = end != text.c_str() && *end == '\0' && std::isfinite(v);
        if (!number || (inclusive ? v < lo : v <= lo))
          return "must be a finite number " + bound + ", got '" + text + "'";
        return {};
      },
      "FINITE " + bound);
}

/// A finite number >= 0.
inline CLI::Validator finite_non_negative() { return finite_above(0, true); }
/// A finite number > 0.
inline CLI::Validator finite_positive() { return finite_above(0, false); }

}  // namespace fishproj::examples
