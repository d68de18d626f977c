// libFuzzer target: the sample and truth CSV readers (host/io/csv.cpp),
// what probe-fw, probe-eval and probe-wellpath read from recorded files.
// Input: byte 0 picks the mode (mod 3), the rest is
//   - 0: a sample file, raw;
//   - 1: a truth file, raw;
//   - 2: a sample file made of the sample header and the input as its rows
//     (so the row checks are reached past the header).
// The bytes go to a file (the readers take a path), gzip-compressed when
// they start with the gzip magic, as the readers tell it.
// Checks, and traps when one breaks:
//  1. no crash under ASan/UBSan; a refusal has a one-line message naming
//     the file, at most a few hundred characters long;
//  2. an accepted file gives finite times that increase, and finite values
//     in every present cell.
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "probe/csv.hpp"

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

const std::string& path() {
  // In run.sh's work folder (FUZZ_WORK), one file per process.
  const char* dir = std::getenv("FUZZ_WORK");
  static const std::string p = std::string(dir ? dir : ".") + "/fuzz_sample_csv_" + std::to_string(getpid()) + ".csv";
  return p;
}

void write(const std::string& text) {
  std::FILE* f = std::fopen(path().c_str(), "wb");
  check(f != nullptr);
  std::fwrite(text.data(), 1, text.size(), f);
  std::fclose(f);
}

void check_error(const probe::CsvError& err) {
  check(!err.message.empty());
  check(err.message.find('\n') == std::string::npos);
  check(err.message.size() < path().size() + 400);
}

void check_unit(const std::optional<probe::UnitSample>& u) {
  if (!u) return;
  for (size_t k = 0; k < 3; ++k) {
    check(std::isfinite(u->gyro_dps[k]) && std::isfinite(u->accel_g[k]) && std::isfinite(u->mag_mgauss[k]));
  }
  check(std::isfinite(u->temp_c));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t mode = data[0] % 3;
  const std::string body(reinterpret_cast<const char*>(data + 1), size - 1);
  probe::CsvError err;
  if (mode == 1) {
    write(body);
    std::vector<probe::TruthRow> rows;
    if (!probe::read_truth_csv(path(), rows, err)) {
      check_error(err);
      return 0;
    }
    for (size_t i = 0; i < rows.size(); ++i) {
      check(std::isfinite(rows[i].t_s) && std::isfinite(rows[i].azimuth_deg) && std::isfinite(rows[i].inclination_deg));
      if (i > 0) check(rows[i].t_s > rows[i - 1].t_s);
    }
    return 0;
  }
  write(mode == 0 ? body : std::string(probe::kSampleHeader) + "\n" + body);
  std::vector<probe::SampleRow> rows;
  if (!probe::read_sample_csv(path(), rows, err)) {
    check_error(err);
    return 0;
  }
  for (size_t i = 0; i < rows.size(); ++i) {
    check(std::isfinite(rows[i].t_s));
    if (i > 0) check(rows[i].t_s > rows[i - 1].t_s);
    check_unit(rows[i].a);
    check_unit(rows[i].b);
    if (rows[i].md_m) check(std::isfinite(*rows[i].md_m));
  }
  return 0;
}
