#pragma once
// Flag checks that CLI11's own do not make: a number must be finite and written in full
// (CLI11 reads "nan", "" and "-1" for an unsigned flag without complaint).

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

namespace gaitsweep::cli {

/// A finite number in [lo, hi] (with its unit in the message).
inline CLI::Validator finiteIn(double lo, double hi, const std::string& unit = "") {
  std::ostringstream range;
  range << "[" << lo << ", " << hi << "]" << (unit.empty() ? "" : " " + unit);
  const std::string allowed = range.str();
  return CLI::Validator(
      [lo, hi, allowed](std::string& text) -> std::string {
        const char* begin = text.c_str();
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(begin, &end);
        if (text.empty() || end == begin || *end != '\0')
          return "'" + text + "' is not a number; allowed: a finite number in " + allowed;
        if (!std::isfinite(v) || errno == ERANGE)
          return "'" + text + "' is not a finite number; allowed: a finite number in " + allowed;
        if (v < lo || v > hi) return "'" + text + "' is out of range; allowed: a finite number in " + allowed;
        return "";
      },
      "NUMBER in " + allowed, "finite");
}

/// A whole number in [0, hi], digits only (no sign, no wrap-around).
inline CLI::Validator wholeIn(unsigned long long hi) {
  const std::string allowed = "a whole number in [0, " + std::to_string(hi) + "]";
  return CLI::Validator(
      [hi, allowed](std::string& text) -> std::string {
        if (text.empty() || text.size() > 20 || text.find_first_not_of("0123456789") != std::string::npos)
          return "'" + text + "' is not " + allowed;
        errno = 0;
        const unsigned long long v = std::strtoull(text.c_str(), nullptr, 10);
        if (errno == ERANGE || v > hi) return "'" + text + "' is out of range; allowed: " + allowed;
        return "";
      },
      "INTEGER in [0, " + std::to_string(hi) + "]", "whole");
}

/// A 64-bit hash as 16 hex digits.
inline CLI::Validator hexHash() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (text.size() != 16 || text.find_first_not_of("0123456789abcdef") != std::string::npos)
          return "'" + text + "' is not a hash; allowed: 16 lower-case hex digits (as `status --json` shows them)";
        return "";
      },
      "HASH", "hash");
}

}  // namespace gaitsweep::cli
