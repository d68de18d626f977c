#pragma once
// Helpers for the sample-pack tests: sample rows made in-process and written
// through the real CSV writer/reader, memory ByteReaders, file bytes, and the
// chips' sample instants.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "hal/sim/sample.hpp"
#include "hal/sim/sample_pack.hpp"
#include "probe/csv.hpp"
#include "probe/sample_pack.hpp"
#include "test_common/run_tool.hpp"

namespace packtest {

inline constexpr int64_t kPowerOnNs = -1'250'000'000;

/// ByteReader over memory; `chunk` > 0 caps every read (short reads).
class MemoryReader final : public hal::sim::ByteReader {
 public:
  explicit MemoryReader(std::vector<uint8_t> bytes, size_t chunk = 0) : bytes_(std::move(bytes)), chunk_(chunk) {}
  size_t read(uint8_t* buf, size_t n) override {
    size_t k = std::min(n, bytes_.size() - pos_);
    if (chunk_ > 0) k = std::min(k, chunk_);
    std::memcpy(buf, bytes_.data() + pos_, k);
    pos_ += k;
    return k;
  }

 private:
  std::vector<uint8_t> bytes_;
  size_t chunk_;
  size_t pos_ = 0;
};

struct RowOptions {
  size_t n = 300;
  bool jitter = false;          ///< irregular spacing and one long gap
  bool unit_b = true;           ///< unit B present at all
  bool gaps = true;             ///< units missing in some rows
  double t0 = 0.0;
};

/// Rows with values that do not fit a float exactly, units missing in some
/// rows, md_m in some rows, a value beyond float's range and a -0.
inline std::vector<probe::SampleRow> make_rows(const RowOptions& o) {
  std::vector<probe::SampleRow> rows;
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> jit(-0.001, 0.001);
  double t = o.t0;
  for (size_t k = 0; k < o.n; ++k) {
    probe::SampleRow r;
    if (o.jitter) {
      t = o.t0 + static_cast<double>(k) / 204.8 + jit(rng);
      if (k >= 150) t += 0.25;  // a gap of ~51 ticks
    } else {
      t = o.t0 + static_cast<double>(k) / 204.8;
    }
    r.t_s = t;
    const double x = static_cast<double>(k);
    for (int unit = 0; unit < 2; ++unit) {
      if (unit == 1 && !o.unit_b) continue;
      if (o.gaps && unit == 1 && k % 50 >= 10 && k % 50 < 15) continue;
      if (o.gaps && unit == 0 && k % 97 == 3) continue;
      probe::UnitSample u;
      for (size_t a = 0; a < 3; ++a) {
        const double s = static_cast<double>(a) + 1.0 + static_cast<double>(unit) * 0.5;
        u.gyro_dps[a] = 100.0 * std::sin(0.013 * x * s) + 1e-7 * x;
        u.accel_g[a] = 0.3 * std::cos(0.007 * x + s) + 1.0 / 3.0;
        u.mag_mgauss[a] = 500.0 * std::sin(0.002 * x - s) + 0.123456789012;
      }
      u.temp_c = 25.0 + 0.001 * x + static_cast<double>(unit);
      if (k == 7) u.gyro_dps[0] = 1e39;   // beyond float: +Inf, as the CSV path makes it
      if (k == 8) u.accel_g[1] = -0.0;
      (unit == 0 ? r.a : r.b) = u;
    }
    if (k % 3 != 0) r.md_m = 0.01 * x + 100.0;
    rows.push_back(r);
  }
  return rows;
}

inline std::string temp(const std::string& name) { return test_common::temp_path(name); }

/// Through the real CSV writer and reader, so the rows are what a CSV gives.
inline std::vector<probe::SampleRow> via_csv(const std::vector<probe::SampleRow>& rows, const std::string& csv) {
  probe::CsvError err;
  probe::SampleCsvWriter w;
  EXPECT_TRUE(w.open(csv, "", err)) << err.message;
  for (const auto& r : rows) w.write(r);
  EXPECT_TRUE(w.close(err)) << err.message;
  std::vector<probe::SampleRow> back;
  EXPECT_TRUE(probe::read_sample_csv(csv, back, err)) << err.message;
  return back;
}

inline std::vector<uint8_t> file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

inline void write_bytes(const std::string& path, const std::vector<uint8_t>& b) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

inline std::vector<uint8_t> pack_bytes(const std::vector<probe::SampleRow>& rows, const std::string& path) {
  probe::CsvError err;
  EXPECT_TRUE(probe::write_sample_pack(rows, path, err)) << err.message;
  return file_bytes(path);
}

/// The chip's output instants (power-on at -1.25 s, D = 2): power-on +
/// floor(m · 10^10 / 2048) ns, for m = 0 .. until `end_s`.
inline std::vector<int64_t> chip_grid(double end_s) {
  std::vector<int64_t> t;
  for (int64_t m = 0;; ++m) {
    const int64_t ns = kPowerOnNs + m * 10'000'000'000 / 2048;
    if (static_cast<double>(ns) * 1e-9 > end_s) break;
    t.push_back(ns);
  }
  return t;
}

/// A sample with every field set to a recognisable non-default value, so a
/// source that leaves `out` alone is seen.
inline hal::sim::PhysicalSample sentinel() {
  hal::sim::PhysicalSample s;
  for (int k = 0; k < 3; ++k) {
    s.gyro_dps[k] = -111.0f - static_cast<float>(k);
    s.accel_g[k] = -222.0f - static_cast<float>(k);
    s.mag_mgauss[k] = -333.0f - static_cast<float>(k);
  }
  s.baro_mbar = -444.0f;
  s.temp_c = -555.0f;
  return s;
}

inline bool has_nan(const hal::sim::PhysicalSample& s) {
  for (int k = 0; k < 3; ++k) {
    if (std::isnan(s.gyro_dps[k]) || std::isnan(s.accel_g[k]) || std::isnan(s.mag_mgauss[k])) return true;
  }
  return std::isnan(s.baro_mbar) || std::isnan(s.temp_c);
}

inline bool same_bits(const hal::sim::PhysicalSample& a, const hal::sim::PhysicalSample& b) {
  static_assert(sizeof(hal::sim::PhysicalSample) == 11 * sizeof(float));
  return std::memcmp(&a, &b, sizeof a) == 0;
}

}  // namespace packtest
