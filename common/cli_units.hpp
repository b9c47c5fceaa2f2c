// CLI11 validators for the quantities of common/units.hpp, so that a malformed
// "--rate 10X" fails at parse time with CLI11's usual one-line message, and for the two
// holes CLI11 leaves in numbers (NaN in a range, a negative count wrapped around).
//
// None of them has a description: CLI11 appends a validator's description to the value's
// name in --help ("--rcvbuf SIZE:SIZE", "--queue N:UINT in [1 - 16777216]"). Each option
// names its value itself, and its help text says the range and the default.
#pragma once

#include <cmath>
#include <string>

#include <CLI/CLI.hpp>

#include "common/units.hpp"

namespace meshcast::common {

inline CLI::Validator rate_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        return parse_rate(text) ? std::string{} : "not a bit rate (e.g. 10M, 1.5G, 500k): " + text;
      },
      "");
}

inline CLI::Validator duration_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        return parse_duration(text) ? std::string{} : "not a duration (e.g. 500ms, 2s): " + text;
      },
      "");
}

inline CLI::Validator size_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        return parse_size(text) ? std::string{} : "not a size (e.g. 1200, 64k, 64M): " + text;
      },
      "");
}

// CLI::Range for a floating-point option, without its hole: NaN fails every comparison, so
// CLI::Range lets "nan" through ("--loss nan" ran with no loss at all).
inline CLI::Validator finite_range(double min, double max) {
  const CLI::Validator range = CLI::Range(min, max);
  return CLI::Validator(
      [range](std::string& text) -> std::string {
        double value = 0;
        if (CLI::detail::lexical_cast(text, value) && std::isnan(value)) return "not a number: " + text;
        return range(text);
      },
      "");
}

// For a 64-bit unsigned option without a range: CLI11 reads "-1" into one as 2^64 - 1.
inline CLI::Validator not_negative() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        return text.rfind('-', 0) == 0 ? "must not be negative: " + text : std::string{};
      },
      "");
}

// A validator of CLI11's own (CLI::Range, CLI::IsMember) without its description, as above.
inline CLI::Validator unlabelled(CLI::Validator validator) {
  validator.description("");
  return validator;
}

}  // namespace meshcast::common
