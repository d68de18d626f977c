#include "hal/trace/text.hpp"

#include <cstdio>
#include <variant>

namespace hal::trace {

int64_t floor_us(int64_t ns) {
  // C++ division truncates toward zero; a dump sorted by time must not fold
  // -0.5 us and +0.5 us onto the same 0.
  int64_t q = ns / 1000;
  if (ns % 1000 < 0) --q;
  return q;
}

std::string format_words(const std::vector<uint16_t>& words, size_t max_words) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string s;
  const size_t n = words.size() < max_words ? words.size() : max_words;
  s.reserve(n * 5 + 3);
  for (size_t i = 0; i < n; ++i) {
    if (i) s.push_back(',');
    const uint16_t w = words[i];
    s.push_back(kHex[(w >> 12) & 0xF]);
    s.push_back(kHex[(w >> 8) & 0xF]);
    s.push_back(kHex[(w >> 4) & 0xF]);
    s.push_back(kHex[w & 0xF]);
  }
  if (n < words.size()) s += "\xE2\x80\xA6";  // U+2026 horizontal ellipsis
  return s;
}

std::string format_seconds(int64_t ns) {
  // Split with unsigned arithmetic so INT64_MIN has a magnitude too.
  const bool neg = ns < 0;
  const uint64_t mag = neg ? 0 - static_cast<uint64_t>(ns) : static_cast<uint64_t>(ns);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%s%llu.%06llu", neg ? "-" : "", static_cast<unsigned long long>(mag / 1'000'000'000u),
                static_cast<unsigned long long>((mag % 1'000'000'000u) / 1000u));
  return buf;
}

std::string status_token(Status s) {
  std::string t = to_string(s);
  for (char& c : t) {
    if (c == ' ') c = '-';
  }
  return t;
}

std::string format_dump_line(const SpiRecord& r) {
  std::string s = std::to_string(floor_us(r.t_ns));
  s += ' ';
  s += std::to_string(static_cast<unsigned>(r.cs));
  s += ' ';
  s += format_words(r.mosi);
  s += ' ';
  s += format_words(r.miso);
  return s;
}

std::string format_event_line(const TraceRecord& rec) {
  if (const auto* s = std::get_if<SpiRecord>(&rec)) {
    if (s->status == Status::kOk) return {};
    return "# " + std::to_string(floor_us(s->t_ns)) + " spi-status cs " + std::to_string(unsigned{s->cs}) + " " +
           status_token(s->status);
  }
  if (const auto* d = std::get_if<DataReadyRecord>(&rec)) {
    std::string line = "# " + std::to_string(floor_us(d->t_ns)) + " data-ready line " +
                       std::to_string(unsigned{d->line}) + " " + status_token(d->status);
    if (d->status == Status::kOk) line += " edge_us " + std::to_string(floor_us(d->edge_ns));
    line += " timeout_us " + std::to_string(d->timeout_us) + " done_us " + std::to_string(floor_us(d->done_ns));
    return line;
  }
  if (const auto* m = std::get_if<DepthRecord>(&rec)) {
    if (!m->valid) return {};  // one per tick; only readings are events
    char md[32];
    std::snprintf(md, sizeof md, "%.4f", m->md_m);
    return "# " + std::to_string(floor_us(m->t_ns)) + " depth md_m " + md;
  }
  if (const auto* r = std::get_if<SerialReadRecord>(&rec)) {
    if (r->data.empty() && (r->status == Status::kOk || r->status == Status::kTimeout)) return {};
    std::string line = "# " + std::to_string(floor_us(r->t_ns)) + " serial-read port " +
                       std::to_string(unsigned{r->port}) + " " + status_token(r->status) + " bytes " +
                       std::to_string(r->data.size());
    return line;
  }
  if (const auto* n = std::get_if<StorageReadRecord>(&rec)) {
    // The CRC names the blob: two traces with the same calibration show the same one.
    char crc[16];
    std::snprintf(crc, sizeof crc, "%08X", crc32_update(0, n->data.data(), n->data.size()));
    return "# " + std::to_string(floor_us(n->t_ns)) + " storage-read offset " + std::to_string(n->offset) +
           " len " + std::to_string(n->len) + " " + status_token(n->status) + " crc32 " + crc;
  }
  const auto& o = std::get<OutputRecord>(rec);
  std::string line = "# " + std::to_string(floor_us(o.t_ns)) + " output line " + std::to_string(unsigned{o.line}) +
                     (o.active ? " active" : " inactive");
  if (o.status != Status::kOk) line += " " + status_token(o.status);
  return line;
}

}  // namespace hal::trace
