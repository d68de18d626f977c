#pragma once
// The words of a TOML file's error lines, one wording for the board's
// probe.toml (config.cpp) and the settings files (tools/common's
// probe/settings_toml.hpp, the same file's [settings] table among them):
// what a node is ("a table", "an integer"), and a number as it is written
// back ("0.25", "1e+06"). Header-only, on toml++ (target hal_linux_toml).
#include <sstream>
#include <string>
#include <string_view>
#include <toml++/toml.h>

namespace hal::linux_io {

/// "a table", "an integer", ... ("nothing" for a missing node).
inline const char* toml_type_name(toml::node_type t) {
  switch (t) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    case toml::node_type::none: break;
  }
  return "nothing";
}

/// `v` as the stream writes it (6 significant digits).
inline std::string toml_number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// The file's text as an error line quotes it (a key, toml++'s description
/// of a parse error, which quotes the file): printable ASCII as written, any
/// other byte as \xNN, at most `max` characters followed by "..." (a quoted
/// key or table name can be any length).
inline std::string toml_quote_text(std::string_view k, size_t max = 80) {
  std::string out;
  for (char c : k) {
    if (out.size() >= max) return out + "...";
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) {
      out += c;
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 0xf];
    }
  }
  return out;
}

}  // namespace hal::linux_io
