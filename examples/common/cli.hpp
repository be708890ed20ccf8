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
#include <sstream>
#include <stdexcept>
#include <string>

/// CLI11_PARSE with exit status 1 for every command-line error (CLI11's own status, 105 for
/// a value a validator refuses and so on, differs from the programs' 1 for bad input) and 0
/// for --help; CLI11 prints the message either way.
#define FISHPROJ_CLI_PARSE(app, argc, argv)            \
  do {                                                 \
    try {                                              \
      (app).parse((argc), (argv));                     \
    } catch (const CLI::ParseError& cli_parse_error) { \
      return (app).exit(cli_parse_error) == 0 ? 0 : 1; \
    }                                                  \
  } while (0)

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

/// The direction "X,Y,Z" of --up: three finite numbers, not all zero.
/// \throws std::invalid_argument saying what is wrong.
inline Eigen::Vector3d parse_up(const std::string& text) {
  std::stringstream in(text);
  Eigen::Vector3d up;
  std::string part;
  int n = 0;
  bool numbers = true;
  while (std::getline(in, part, ',')) {
    char* end = nullptr;
    const double v = std::strtod(part.c_str(), &end);
    numbers = numbers && n < 3 && end != part.c_str() && *end == '\0' && std::isfinite(v);
    if (n < 3) up[n] = v;
    ++n;
  }
  if (!numbers || n != 3) {
    throw std::invalid_argument("--up needs three finite numbers X,Y,Z, got '" + text + "'");
  }
  if (!(up.norm() > 0)) throw std::invalid_argument("--up must not be zero, got '" + text + "'");
  return up;
}

}  // namespace fishproj::examples
