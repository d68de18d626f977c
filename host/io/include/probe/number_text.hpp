#pragma once
// Numbers typed by a user (command-line options, surface commands) where a
// physical value is meant. Host-only.
#include <string>
#include <string_view>

namespace probe {

/// A plain decimal number that is the whole of `text`: digits, one point,
/// an optional sign and exponent. Refused: hexadecimal ("0x10" would read as
/// 16), inf and nan, values beyond double range, and non-zero values smaller
/// in magnitude than the smallest normal float (1.2e-38: a denormal such as
/// 1e-45 is no physical quantity, and turns to 0 or garbage on the probe).
/// False leaves `v` unchanged.
bool parse_decimal(std::string_view text, double& v);

/// A limit as a reader writes it: "0.01", "60", "20000", "1e+06" (%g).
std::string limit_text(double v);

/// `text` for an error message: its first `max` characters, then "..." if
/// there are more; control characters written as \n, \r, \t or \xHH, so
/// the message stays one line.
std::string quote_text(std::string_view text, size_t max = 80);

}  // namespace probe
