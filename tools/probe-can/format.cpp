#include "probe_can/format.hpp"

#include <cctype>
#include <cstdio>

namespace probe_can {

std::string candump_line(const std::string& ifname, const hal::CanFrame& f) {
  char id[16];
  if (f.extended) std::snprintf(id, sizeof id, "%08X", static_cast<unsigned>(f.id & 0x1FFFFFFFu));
  else std::snprintf(id, sizeof id, "%03X", static_cast<unsigned>(f.id & 0x7FFu));
  char len[16];
  if (f.fd) std::snprintf(len, sizeof len, "  [%02u]", static_cast<unsigned>(f.len));
  else std::snprintf(len, sizeof len, "   [%u]", static_cast<unsigned>(f.len));
  std::string s = "  " + ifname + "  " + id + len;
  const size_t n = f.len <= f.data.size() ? f.len : f.data.size();
  for (size_t i = 0; i < n; ++i) {
    char b[4];
    std::snprintf(b, sizeof b, "%02X", static_cast<unsigned>(f.data[i]));
    s += i == 0 ? "  " : " ";
    s += b;
  }
  return s;
}

namespace {
int hex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
}  // namespace

std::optional<hal::CanFrame> parse_cansend(const std::string& text, std::string& err) {
  const size_t hash = text.find('#');
  const std::string bad = "'" + text + "': expected ID#DATA, e.g. 601#0101 (3 hex digits for 11-bit ids, 8 for 29-bit)";
  if (hash == std::string::npos) {
    err = bad;
    return std::nullopt;
  }
  const std::string id = text.substr(0, hash), data = text.substr(hash + 1);
  if (id.size() != 3 && id.size() != 8) {
    err = bad;
    return std::nullopt;
  }
  hal::CanFrame f;
  uint32_t v = 0;
  for (char c : id) {
    const int h = hex(c);
    if (h < 0) {
      err = bad;
      return std::nullopt;
    }
    v = (v << 4) | static_cast<uint32_t>(h);
  }
  f.extended = id.size() == 8;
  if (f.extended ? v > 0x1FFFFFFFu : v > 0x7FFu) {
    err = "'" + text + "': id out of range (11-bit ≤ 7FF, 29-bit ≤ 1FFFFFFF)";
    return std::nullopt;
  }
  f.id = v;
  if (!data.empty() && (data[0] == 'R' || data[0] == 'r' || data[0] == '#')) {
    err = "'" + text + "': remote and CAN FD frames are not supported";
    return std::nullopt;
  }
  size_t i = 0;
  while (i < data.size()) {
    if (data[i] == '.') {
      ++i;
      continue;
    }
    if (i + 1 >= data.size() || hex(data[i]) < 0 || hex(data[i + 1]) < 0) {
      err = "'" + text + "': data must be hex byte pairs";
      return std::nullopt;
    }
    if (f.len >= 8) {
      err = "'" + text + "': more than 8 data bytes";
      return std::nullopt;
    }
    f.data[f.len++] = static_cast<uint8_t>(hex(data[i]) * 16 + hex(data[i + 1]));
    i += 2;
  }
  return f;
}

}  // namespace probe_can
