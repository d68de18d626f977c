// Sample pack: format, checked streaming reader, and the shared-window source
// (hal/sim/sample_pack.hpp; format and rules in hal/sim/README.md).
#include "hal/sim/sample_pack.hpp"

#include <cmath>
#include <cstring>

#include "mathf/little_endian.hpp"

namespace hal::sim {

namespace {

// Half a 204.8 Hz tick, written as CsvSampleSource writes it so the double is
// the same one.
constexpr double kHalfTickS = 0.5 / 204.8;

constexpr uint8_t kMagic[4] = {'P', 'S', 'M', 'P'};

// CRC-32 by nibbles: a 16-entry table (64 bytes of flash) instead of 1 KiB.
constexpr uint32_t nibble_entry(uint32_t i) {
  uint32_t c = i;
  for (int k = 0; k < 4; ++k) c = (c & 1u) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
  return c;
}
constexpr uint32_t kNibble[16] = {
    nibble_entry(0),  nibble_entry(1),  nibble_entry(2),  nibble_entry(3),
    nibble_entry(4),  nibble_entry(5),  nibble_entry(6),  nibble_entry(7),
    nibble_entry(8),  nibble_entry(9),  nibble_entry(10), nibble_entry(11),
    nibble_entry(12), nibble_entry(13), nibble_entry(14), nibble_entry(15)};

using namespace mathf::le;  // the formats' little-endian fields

uint32_t row_crc(const uint8_t* row, size_t body_bytes, uint32_t index) {
  uint8_t idx[4];
  put_u32(idx, index);
  return pack_crc32(pack_crc32(0, idx, sizeof idx), row, body_bytes);
}

// The ten values of a unit in file order.
void unit_values(const PackUnit& u, float (&v)[10]) {
  for (int k = 0; k < 3; ++k) {
    v[k] = u.gyro_dps[k];
    v[3 + k] = u.accel_g[k];
    v[6 + k] = u.mag_mgauss[k];
  }
  v[9] = u.temp_c;
}

void copy_unit(const PackUnit& u, PhysicalSample& out) {
  // Exactly the fields CsvSampleSource sets (baro_mbar is not in the CSV).
  for (int k = 0; k < 3; ++k) {
    out.gyro_dps[k] = u.gyro_dps[k];
    out.accel_g[k] = u.accel_g[k];
    out.mag_mgauss[k] = u.mag_mgauss[k];
  }
  out.temp_c = u.temp_c;
}

}  // namespace

const char* to_string(PackStatus s) {
  switch (s) {
    case PackStatus::kOk: return "ok";
    case PackStatus::kEnd: return "end of pack";
    case PackStatus::kTruncated: return "truncated";
    case PackStatus::kBadMagic: return "not a sample pack (bad magic)";
    case PackStatus::kBadVersion: return "unsupported sample pack version";
    case PackStatus::kHeaderCrc: return "header CRC-32 mismatch";
    case PackStatus::kBadHeader: return "inconsistent header";
    case PackStatus::kNoRows: return "no rows";
    case PackStatus::kRowCrc: return "row CRC-32 mismatch";
    case PackStatus::kBadRow: return "invalid row";
    case PackStatus::kTrailingData: return "data after the last row";
  }
  return "unknown status";
}

uint32_t pack_crc32(uint32_t crc, const uint8_t* data, size_t len) {
  uint32_t c = ~crc;
  for (size_t i = 0; i < len; ++i) {
    c ^= data[i];
    c = kNibble[c & 0x0Fu] ^ (c >> 4);
    c = kNibble[c & 0x0Fu] ^ (c >> 4);
  }
  return ~c;
}

// ---------------------------------------------------------------------------
// Encoding

void encode_pack_header(const PackHeader& h, uint8_t (&out)[kPackHeaderBytes]) {
  std::memcpy(out, kMagic, sizeof kMagic);
  put_u16(out + 4, h.version);
  put_u16(out + 6, static_cast<uint16_t>(kPackHeaderBytes));
  put_u16(out + 8, static_cast<uint16_t>(pack_row_bytes(h.units)));
  out[10] = h.units;
  out[11] = h.flags;
  put_u32(out + 12, h.rows);
  put_f64(out + 16, h.t_first_s);
  put_f64(out + 24, h.t_last_s);
  put_u32(out + 32, pack_crc32(0, out, 32));
}

PackStatus decode_pack_header(const uint8_t (&in)[kPackHeaderBytes], PackHeader& h) {
  if (std::memcmp(in, kMagic, sizeof kMagic) != 0) return PackStatus::kBadMagic;
  h.version = get_u16(in + 4);
  if (h.version != kPackVersion) return PackStatus::kBadVersion;
  if (get_u32(in + 32) != pack_crc32(0, in, 32)) return PackStatus::kHeaderCrc;
  const uint16_t header_bytes = get_u16(in + 6);
  h.row_bytes = get_u16(in + 8);
  h.units = in[10];
  h.flags = in[11];
  h.rows = get_u32(in + 12);
  h.t_first_s = get_f64(in + 16);
  h.t_last_s = get_f64(in + 24);
  if (header_bytes != kPackHeaderBytes) return PackStatus::kBadHeader;
  if ((h.units & ~(kPackUnitA | kPackUnitB)) != 0 || (h.flags & ~kPackHasMd) != 0) return PackStatus::kBadHeader;
  if (h.row_bytes != pack_row_bytes(h.units)) return PackStatus::kBadHeader;
  if (h.rows == 0) return PackStatus::kNoRows;
  if (!std::isfinite(h.t_first_s) || !std::isfinite(h.t_last_s)) return PackStatus::kBadHeader;
  // One row: first == last; more: first < last (times increase strictly).
  if (h.rows == 1 ? !(h.t_first_s == h.t_last_s) : !(h.t_first_s < h.t_last_s)) return PackStatus::kBadHeader;
  return PackStatus::kOk;
}

size_t encode_pack_row(const PackRow& r, uint32_t index, uint8_t units, uint8_t* out, size_t cap) {
  const size_t n = pack_row_bytes(units);
  if (out == nullptr || cap < n) return 0;
  uint8_t flags = static_cast<uint8_t>(r.flags & kPackRowMd);
  put_f64(out, r.t_s);
  put_f64(out + 8, r.has_md() ? r.md_m : 0.0);
  size_t at = 17;
  for (int u = 0; u < 2; ++u) {
    if ((units & (1u << u)) == 0) continue;
    float v[10] = {};
    if (r.has_unit(u)) {
      flags = static_cast<uint8_t>(flags | (kPackRowUnitA << u));
      unit_values(r.unit[u], v);
    }
    for (int k = 0; k < 10; ++k) put_f32(out + at + 4 * static_cast<size_t>(k), v[k]);
    at += kPackUnitBytes;
  }
  out[16] = flags;
  put_u32(out + at, row_crc(out, at, index));
  return n;
}

PackStatus decode_pack_row(const uint8_t* in, uint32_t index, const PackHeader& h, PackRow& r) {
  const size_t n = pack_row_bytes(h.units);
  if (get_u32(in + n - 4) != row_crc(in, n - 4, index)) return PackStatus::kRowCrc;
  r = PackRow{};
  r.t_s = get_f64(in);
  r.md_m = get_f64(in + 8);
  r.flags = in[16];
  uint8_t allowed = h.has_md() ? kPackRowMd : 0;
  if (h.has_unit(0)) allowed = static_cast<uint8_t>(allowed | kPackRowUnitA);
  if (h.has_unit(1)) allowed = static_cast<uint8_t>(allowed | kPackRowUnitB);
  if ((r.flags & ~allowed) != 0) return PackStatus::kBadRow;
  if (!std::isfinite(r.t_s)) return PackStatus::kBadRow;
  if (r.has_md() ? !std::isfinite(r.md_m) : r.md_m != 0.0) return PackStatus::kBadRow;
  if (!r.has_md()) r.md_m = 0.0;  // no -0.0 either
  size_t at = 17;
  for (int u = 0; u < 2; ++u) {
    if (!h.has_unit(u)) continue;
    if (r.has_unit(u)) {
      float v[10];
      for (int k = 0; k < 10; ++k) {
        v[k] = get_f32(in + at + 4 * static_cast<size_t>(k));
        // ±Inf can come from the CSV (a double beyond float's range) and the
        // chip saturates it; NaN cannot, and must never reach the chip.
        if (std::isnan(v[k])) return PackStatus::kBadRow;
      }
      PackUnit& pu = r.unit[u];
      for (int k = 0; k < 3; ++k) {
        pu.gyro_dps[k] = v[k];
        pu.accel_g[k] = v[3 + k];
        pu.mag_mgauss[k] = v[6 + k];
      }
      pu.temp_c = v[9];
    }
    at += kPackUnitBytes;
  }
  return PackStatus::kOk;
}

// ---------------------------------------------------------------------------
// PackReader

size_t PackReader::read_full(uint8_t* buf, size_t n) {
  size_t got = 0;
  while (got < n) {
    size_t r = in_.read(buf + got, n - got);
    if (r == 0) break;
    if (r > n - got) r = n - got;  // a reader claiming more than asked
    got += r;
  }
  return got;
}

PackStatus PackReader::open() {
  if (opened_) return status_;
  opened_ = true;
  uint8_t h[kPackHeaderBytes];
  const size_t got = read_full(h, sizeof h);
  if (got < sizeof h) {
    truncated_got_ = got;
    return fail(PackStatus::kTruncated);
  }
  const PackStatus s = decode_pack_header(h, header_);
  if (s != PackStatus::kOk) return fail(s);
  header_ok_ = true;
  return status_;
}

PackStatus PackReader::next(PackRow& row) {
  if (!opened_) open();
  if (status_ != PackStatus::kOk) return status_;
  if (rows_read_ == header_.rows) {
    uint8_t extra = 0;
    if (in_.read(&extra, 1) != 0) return fail(PackStatus::kTrailingData);
    // The header's summary bits must be what the rows showed.
    if (seen_units_ != header_.units || seen_md_ != header_.has_md()) return fail(PackStatus::kBadHeader);
    return status_ = PackStatus::kEnd;
  }
  const size_t n = header_.row_bytes;
  const size_t got = read_full(buf_, n);
  if (got < n) {
    truncated_got_ = got;
    return fail(PackStatus::kTruncated);
  }
  PackRow r;
  const PackStatus s = decode_pack_row(buf_, rows_read_, header_, r);
  if (s != PackStatus::kOk) return fail(s);
  // Times: the header's first, strictly increasing, never past the header's
  // last, and the last row at exactly it.
  if (rows_read_ == 0 ? !(r.t_s == header_.t_first_s) : !(r.t_s > prev_t_s_)) return fail(PackStatus::kBadRow);
  if (!(r.t_s <= header_.t_last_s)) return fail(PackStatus::kBadRow);
  if (rows_read_ + 1 == header_.rows && !(r.t_s == header_.t_last_s)) return fail(PackStatus::kBadRow);
  prev_t_s_ = r.t_s;
  seen_units_ = static_cast<uint8_t>(seen_units_ | ((r.flags >> 1) & (kPackUnitA | kPackUnitB)));
  seen_md_ = seen_md_ || r.has_md();
  ++rows_read_;
  row = r;
  return PackStatus::kOk;
}

// ---------------------------------------------------------------------------
// PackStream

PackStatus PackStream::open() { return reader_.open(); }

bool PackStream::load() {
  if (reader_.status() != PackStatus::kOk) return false;
  PackRow r;
  if (reader_.next(r) != PackStatus::kOk) return false;
  if (count_ == kWindowRows) {
    const PackRow& old = at(base_);
    for (int u = 0; u < 2; ++u) {
      if (!old.has_unit(u)) continue;
      carry_[u] = old.unit[u];
      carry_valid_[u] = true;
    }
    ++base_;
    --count_;
  }
  at(base_ + count_) = r;
  ++count_;
  return true;
}

PackStream::Hit PackStream::find(int64_t t_ns, uint32_t& cursor) {
  Hit hit;
  open();
  if (count_ == 0 && !load()) return hit;  // no first row: bad header or row 0
  // The same conversion and comparisons as CsvSampleSource::row_at.
  const double t_s = static_cast<double>(t_ns) * 1e-9;
  if (t_s <= header().t_first_s) {  // == row 0's t_s (PackReader checks it)
    if (base_ != 0) {
      ++misses_;
      hit.kind = Find::kMiss;
      return hit;
    }
    cursor = 0;
    hit.kind = Find::kRow;
    hit.index = 0;
    hit.row = &at(0);
    return hit;
  }
  // f: the last row at or before t_s, from the consumer's cursor.
  uint32_t f = cursor;
  if (f < base_) f = base_;
  if (f > newest()) f = newest();
  while (f > base_ && at(f).t_s > t_s) --f;
  if (at(f).t_s > t_s) {
    // Its row has left the window (base_ > 0 here: row 0 is at or before t_s).
    cursor = f;
    ++misses_;
    hit.kind = Find::kMiss;
    return hit;
  }
  for (;;) {
    // load() drops the oldest row only when the window is full, so f (the
    // newest row then) stays.
    if (f == newest() && !load()) break;
    if (at(f + 1).t_s <= t_s) {
      ++f;
    } else {
      break;
    }
  }
  cursor = f;
  if (f == newest()) {
    // No row after f: the pack has ended, or failed after f.
    if (reader_.status() != PackStatus::kEnd) return hit;
    if (t_s > at(f).t_s + kHalfTickS) return hit;
    hit.kind = Find::kRow;
    hit.index = f;
    hit.row = &at(f);
    return hit;
  }
  // Nearest of f and f + 1; a tie goes to the earlier row.
  const uint32_t i = (t_s - at(f).t_s) <= (at(f + 1).t_s - t_s) ? f : f + 1;
  hit.kind = Find::kRow;
  hit.index = i;
  hit.row = &at(i);
  return hit;
}

bool PackStream::md_at(int64_t t_ns, double& md_m) {
  const Hit hit = find(t_ns, md_cursor_);
  if (hit.kind != Find::kRow || !hit.row->has_md()) return false;
  md_m = hit.row->md_m;
  return true;
}

const PackUnit* PackStream::carry(int unit) const {
  if (unit < 0 || unit > 1 || !carry_valid_[unit]) return nullptr;
  return &carry_[unit];
}

// ---------------------------------------------------------------------------
// PackSampleSource

bool PackSampleSource::sample_at(int64_t t_ns, PhysicalSample& out) {
  last_row_ = -1;
  last_has_md_ = false;
  if (unit_ < 0 || unit_ > 1) return false;
  const PackStream::Hit hit = stream_.find(t_ns, cursor_);
  switch (hit.kind) {
    case PackStream::Find::kEnd:
      return false;
    case PackStream::Find::kMiss:
      ++misses_;
      if (const PackUnit* c = stream_.carry(unit_)) copy_unit(*c, out);
      return true;
    case PackStream::Find::kRow:
      break;
  }
  ++served_;
  last_row_ = hit.index;
  last_has_md_ = hit.row->has_md();
  last_md_ = hit.row->md_m;
  // A gap in this unit's data: leave `out` alone, as CsvSampleSource does.
  if (hit.row->has_unit(unit_)) copy_unit(hit.row->unit[unit_], out);
  return true;
}

bool PackSampleSource::last_md(double& md_m) const {
  if (!last_has_md_) return false;
  md_m = last_md_;
  return true;
}

}  // namespace hal::sim
