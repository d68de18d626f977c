#include "probe/number_text.hpp"

#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace probe {

bool parse_decimal(std::string_view text, double& v) {
  if (text.empty() || text.size() > 64) return false;
  // Only the characters of a decimal number: this keeps out hex, inf, nan
  // and locale surprises before strtod sees the text.
  bool digit = false;
  for (const char c : text) {
    if (c >= '0' && c <= '9') {
      digit = true;
      continue;
    }
    if (c != '.' && c != '+' && c != '-' && c != 'e' && c != 'E') return false;
  }
  if (!digit) return false;
  const std::string s(text);
  errno = 0;
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(x)) return false;
  if (x != 0.0 && std::fabs(x) < static_cast<double>(FLT_MIN)) return false;
  v = x;
  return true;
}

std::string limit_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string quote_text(std::string_view text, size_t max) {
  std::string out;
  size_t shown = 0;
  for (const char c : text) {
    if (shown == max) return out + "...";
    ++shown;
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace probe
