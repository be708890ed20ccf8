// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Command-line validators shared by the example programs (CLI11's NonNegativeNumber and
/// PositiveNumber let NaN through and print the whole range of a double in their messages).
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
#include <fishproj/warp/fused_warp.hpp>
#include <map>
#include <string>

namespace fishproj::examples {

/// A finite number > 0, or >= 0 with `allow_zero`.
inline CLI::Validator finite_number(bool allow_zero) {
  const std::string bound = allow_zero ? ">= 0" : "> 0";
  return CLI::Validator(
      [allow_zero, bound](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        const bool number = end != text.c_str() && *end == '\0' && std::isfinite(v);
        if (!number || v < 0 || (v == 0 && !allow_zero))
          return "must be a finite number " + bound + ", got '" + text + "'";
        return {};
      },
      "FINITE " + bound);
}

/// A finite number >= 0.
inline CLI::Validator finite_non_negative() { return finite_number(true); }
/// A finite number > 0.
inline CLI::Validator finite_positive() { return finite_number(false); }

/// The names of the crop warps' anti-aliasing modes, for CLI::CheckedTransformer.
inline const std::map<std::string, AntiAlias>& anti_alias_names() {
  static const std::map<std::string, AntiAlias> names{{"none", AntiAlias::kNone},
                                                      {"supersample", AntiAlias::kSupersample},
                                                      {"pyramid", AntiAlias::kPyramid}};
  return names;
}

}  // namespace fishproj::examples
