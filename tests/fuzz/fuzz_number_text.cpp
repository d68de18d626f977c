// libFuzzer target: the numbers a user types (host/io probe/number_text.hpp,
// tools/common probe/cli_number.hpp): every numeric option of the tools and
// probe-surface's command values go through them.
// Input: byte 0 picks the mode (mod 3), bytes 1-4 a range, the rest is text
//   - 0: parse_decimal on the text;
//   - 1: decimal_in(lo, hi) and integer_in(lo, hi) on the text, the range
//        from bytes 1-4 (small or up to the limits of long long);
//   - 2: a recipe: a double from the input's bytes, printed as %.17g, %g or
//        %.3e, must parse back (when finite and not denormal) to a value
//        that prints the same.
// Checks, and traps when one breaks:
//  1. parse_decimal accepts only decimal text (no hex, inf, nan, no letters
//     but e/E), gives a finite value, zero or of magnitude >= FLT_MIN, and
//     leaves the value alone when it refuses;
//  2. an option check accepts a text only when its exact value lies in the
//     range (an integer's digits compared as text, so a saturated strtoll
//     cannot pass), and refuses in one line quoting at most ~80 characters;
//  3. quote_text shows at most max characters (each at most 4 when
//     escaped, then "...") and no control character.
#include <cfloat>
#include <climits>
#include <cstdlib>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "probe/cli_number.hpp"
#include "probe/number_text.hpp"

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

bool decimal_chars(const std::string& s) {
  for (const char c : s) {
    if (!((c >= '0' && c <= '9') || c == '.' || c == '+' || c == '-' || c == 'e' || c == 'E')) return false;
  }
  return true;
}

// The integer the text spells (sign, then at most 20 digits), exactly:
// true when it lies in [lo, hi] (an __int128 holds 20 digits).
bool integer_text_in(const std::string& s, long long lo, long long hi) {
  size_t i = 0;
  bool neg = false;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) neg = s[i++] == '-';
  if (s.size() - i > 20) return false;
  __int128 v = 0;
  for (; i < s.size(); ++i) v = v * 10 + (s[i] - '0');
  if (neg) v = -v;
  return v >= lo && v <= hi;
}

void check_message(const std::string& m) {
  check(!m.empty() && m.find('\n') == std::string::npos && m.size() < 4 * 80 + 100);
}

std::string run(const CLI::Validator& v, const std::string& text, std::string& value) {
  value = text;
  return v(value);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 5) return 0;
  const uint8_t mode = data[0] % 3;
  const std::string text(reinterpret_cast<const char*>(data + 5), size - 5);

  const std::string q = probe::quote_text(text, data[1] % 100);
  check(q.size() <= 4 * static_cast<size_t>(data[1] % 100) + 3);
  for (const char c : q) check(static_cast<unsigned char>(c) >= 0x20 && c != 0x7f);

  if (mode == 0) {
    double v = 12345.0;
    if (probe::parse_decimal(text, v)) {
      check(decimal_chars(text) && !text.empty());
      check(std::isfinite(v) && (v == 0.0 || std::fabs(v) >= static_cast<double>(FLT_MIN)));
    } else {
      check(v == 12345.0);
    }
    return 0;
  }
  if (mode == 1) {
    // Decimal range: two finite numbers from the bytes, ordered.
    const double a = (static_cast<int8_t>(data[1]) * 100.0) / (1 + data[2]);
    const double b = a + data[3] * 0.5;
    const bool lo_open = (data[4] & 1) != 0;
    std::string value;
    const std::string derr = run(probe::cli::decimal_in(a, b, lo_open), text, value);
    if (derr.empty()) {
      double v = 0.0;
      check(probe::parse_decimal(text, v));
      check(v >= a && v <= b && !(lo_open && v == a));
    } else {
      check_message(derr);
    }
    // Integer range: small, or reaching the limits of long long.
    long long lo, hi;
    switch (data[4] >> 6) {
      case 0: lo = static_cast<int8_t>(data[1]); hi = lo + data[3]; break;
      case 1: lo = 0; hi = LLONG_MAX; break;
      case 2: lo = LLONG_MIN; hi = 0; break;
      default: lo = LLONG_MIN; hi = LLONG_MAX; break;
    }
    const std::string ierr = run(probe::cli::integer_in(lo, hi), text, value);
    if (ierr.empty()) {
      size_t i = (!text.empty() && (text[0] == '+' || text[0] == '-')) ? 1 : 0;
      check(i < text.size());
      for (; i < text.size(); ++i) check(text[i] >= '0' && text[i] <= '9');
      check(integer_text_in(text, lo, hi));
    } else {
      check_message(ierr);
    }
    return 0;
  }
  // Recipe: a double printed three ways parses back to itself (or refuses
  // only what it must: denormals; non-finite bytes are skipped).
  if (size < 13) return 0;
  double x;
  std::memcpy(&x, data + 5, sizeof x);
  if (!std::isfinite(x)) return 0;
  const char* formats[] = {"%.17g", "%g", "%.3e"};
  for (const char* f : formats) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, x);
    double back = 0.0;
    const double printed = std::strtod(buf, nullptr);
    const bool tiny = printed != 0.0 && std::fabs(printed) < static_cast<double>(FLT_MIN);
    const bool ok = probe::parse_decimal(buf, back);
    check(ok == (!tiny && std::isfinite(printed)));  // "%.3e" of DBL_MAX rounds past it
    if (ok) check(back == printed);
  }
  return 0;
}
