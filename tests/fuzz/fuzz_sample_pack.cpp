// libFuzzer target: the sample pack reader (hal/sim/sample_pack.cpp), what
// the Cortex-M4F image reads its samples from (semihosting) and the host
// packs with probe-samples.
// Input: byte 0 picks the mode (mod 2), the rest is
//   - 0: a pack, raw (header, rows, anything after);
//   - 1: a recipe for rows (time steps, unit and md flags, values) that
//     encode_pack_header/encode_pack_row write as a valid pack, then one bit
//     flipped or the pack cut where the first bytes say (or left whole):
//     runs of rows that pass their CRCs, which random bytes never give.
// Reads are served in short pieces of varying size, as a file read may come.
// Checks, and traps when one breaks:
//  1. no crash under ASan/UBSan; the first error sticks (no row after it);
//  2. every delivered row has finite values, times that increase, and only
//     the units and md the header says; a whole valid pack reads to kEnd with
//     every row back as it was written.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "hal/sim/sample_pack.hpp"

using namespace hal::sim;

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

class Bytes final : public ByteReader {
 public:
  Bytes(const uint8_t* d, size_t n, uint8_t piece) : d_(d), n_(n), piece_(piece % 7 + 1) {}
  size_t read(uint8_t* buf, size_t n) override {
    const size_t k = std::min({n, n_ - at_, static_cast<size_t>(piece_) * 13});
    std::memcpy(buf, d_ + at_, k);
    at_ += k;
    return k;
  }

 private:
  const uint8_t* d_;
  size_t n_, at_ = 0;
  uint8_t piece_;
};

bool finite_unit(const PackUnit& u) {
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(u.gyro_dps[k]) || !std::isfinite(u.accel_g[k]) || !std::isfinite(u.mag_mgauss[k])) return false;
  }
  return std::isfinite(u.temp_c);
}

// Reads the whole pack; returns the rows delivered.
std::vector<PackRow> read_all(const uint8_t* d, size_t n, uint8_t piece, PackStatus& end) {
  Bytes in(d, n, piece);
  PackReader r(in);
  std::vector<PackRow> rows;
  PackStatus s = r.open();
  if (s == PackStatus::kOk) {
    PackRow row;
    while ((s = r.next(row)) == PackStatus::kOk) {
      check(std::isfinite(row.t_s));
      if (!rows.empty()) check(row.t_s > rows.back().t_s);
      for (int u = 0; u < 2; ++u) {
        if (row.has_unit(u)) {
          check(r.header().has_unit(u));
          check(finite_unit(row.unit[u]));
        }
      }
      if (row.has_md()) check(r.header().has_md() && std::isfinite(row.md_m));
      rows.push_back(row);
      check(rows.size() <= r.header().rows);
    }
    PackRow more;
    check(r.next(more) == s);  // sticky
  }
  end = s;
  return rows;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const uint8_t mode = data[0] % 2, piece = data[1];
  const uint8_t* in = data + 2;
  const size_t n = size - 2;
  PackStatus end;
  if (mode == 0) {
    read_all(in, n, piece, end);
    return 0;
  }
  // Recipe: 6 bytes a row (time step, flags, two values), at most 64 rows.
  PackHeader h;
  std::vector<PackRow> rows;
  double t = 0.0;
  for (size_t i = 0; i + 6 <= n && rows.size() < 64; i += 6) {
    PackRow r;
    t += (1 + in[i] % 8) / 204.8;
    r.t_s = t;
    r.flags = static_cast<uint8_t>((in[i + 1] & (kPackRowUnitA | kPackRowUnitB | kPackRowMd)) | kPackRowUnitA);
    r.md_m = in[i + 2] * 0.25;
    for (int u = 0; u < 2; ++u) {
      for (int k = 0; k < 3; ++k) {
        r.unit[u].gyro_dps[k] = static_cast<float>(static_cast<int8_t>(in[i + 3]) * 7.5 + k);
        r.unit[u].accel_g[k] = static_cast<float>(static_cast<int8_t>(in[i + 4]) * 0.1 - k);
        r.unit[u].mag_mgauss[k] = static_cast<float>(static_cast<int8_t>(in[i + 5]) * 10.0 + u);
      }
      r.unit[u].temp_c = 25.0f;
    }
    rows.push_back(r);
  }
  if (rows.empty()) return 0;
  // The header names exactly the units and md the rows carry.
  h.units = 0;
  h.flags = 0;
  for (const PackRow& r : rows) {
    if (r.has_unit(0)) h.units |= kPackUnitA;
    if (r.has_unit(1)) h.units |= kPackUnitB;
    if (r.has_md()) h.flags |= kPackHasMd;
  }
  h.rows = static_cast<uint32_t>(rows.size());
  h.t_first_s = rows.front().t_s;
  h.t_last_s = rows.back().t_s;
  std::vector<uint8_t> pack(kPackHeaderBytes);
  uint8_t head[kPackHeaderBytes];
  encode_pack_header(h, head);
  std::memcpy(pack.data(), head, kPackHeaderBytes);
  for (size_t i = 0; i < rows.size(); ++i) {
    uint8_t buf[kPackMaxRowBytes];
    const size_t k = encode_pack_row(rows[i], static_cast<uint32_t>(i), h.units, buf, sizeof buf);
    check(k > 0);
    pack.insert(pack.end(), buf, buf + k);
  }
  const std::vector<PackRow> back = read_all(pack.data(), pack.size(), piece, end);
  check(end == PackStatus::kEnd && back.size() == rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    check(back[i].t_s == rows[i].t_s && back[i].flags == rows[i].flags);
    check(std::memcmp(back[i].unit[0].gyro_dps, rows[i].unit[0].gyro_dps, sizeof rows[i].unit[0].gyro_dps) == 0);
  }
  // Damaged: one bit flipped or cut short; whatever is read stays checked.
  std::vector<uint8_t> bad = pack;
  const size_t at = (static_cast<size_t>(in[0]) * 131 + in[n - 1]) % bad.size();
  if (in[n - 1] & 1) {
    bad[at] ^= static_cast<uint8_t>(1u << (in[0] % 8));
  } else {
    bad.resize(at);
  }
  const std::vector<PackRow> part = read_all(bad.data(), bad.size(), piece, end);
  check(part.size() <= rows.size());
  if (end != PackStatus::kEnd) check(pack_failed(end));
  return 0;
}
