#pragma once
// CLI11 checks for numeric options (header-only; the tool links CLI11 and
// probe_io). A value must be a plain decimal number (probe/number_text.hpp:
// no hex, inf, nan or denormal) within the option's range; the error names
// the value and prints the range readably ("--timeout: 'nan' is not a
// decimal number in [0.01, 60]").
#include <CLI/CLI.hpp>

#include <cerrno>
#include <cstdlib>
#include <string>

#include "probe/number_text.hpp"

namespace probe::cli {

/// [lo, hi], or (lo, hi] with lo_open.
inline CLI::Validator decimal_in(double lo, double hi, bool lo_open = false) {
  const std::string range = std::string(lo_open ? "(" : "[") + limit_text(lo) + ", " + limit_text(hi) + "]";
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        double v = 0.0;
        if (!parse_decimal(s, v)) return "'" + quote_text(s) + "' is not a decimal number in " + range;
        if (v < lo || v > hi || (lo_open && v == lo)) return quote_text(s) + " is out of range " + range;
        return {};
      },
      "NUMBER in " + range);
}

/// A whole number in [lo, hi], decimal digits only (no "0x10", no "1e3").
inline CLI::Validator integer_in(long long lo, long long hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        size_t i = (!s.empty() && (s[0] == '-' || s[0] == '+')) ? 1 : 0;
        bool ok = i < s.size() && s.size() <= 20;
        for (; ok && i < s.size(); ++i) ok = s[i] >= '0' && s[i] <= '9';
        if (!ok) return "'" + quote_text(s) + "' is not a whole number in " + range;
        // strtoll saturates: 20 digits past the limits of long long would
        // read as LLONG_MAX, inside a range that reaches it.
        errno = 0;
        const long long v = std::strtoll(s.c_str(), nullptr, 10);
        if (errno == ERANGE || v < lo || v > hi) return s + " is out of range " + range;
        return {};
      },
      "INT in " + range);
}

}  // namespace probe::cli
