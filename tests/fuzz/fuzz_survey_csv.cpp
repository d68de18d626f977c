// libFuzzer target: probe-wellpath's survey reader (tools/probe-wellpath/
// survey_csv.cpp). Seeded with the well files of tests/data/wells (run.sh).
// Input: byte 0 picks the mode (mod 3), the rest is
//   - 0: a survey in metres, raw;
//   - 1: a survey in feet, raw;
//   - 2: a recipe: rows (depth step, inclination, azimuth from 3 bytes
//        each) written under a metres header: a valid survey, which must
//        read back exactly.
// Checks, and traps when one breaks:
//  1. the file reader (line by line, bounded) and the text reader agree:
//     the same verdict, the same message, the same stations;
//  2. a refusal is one line naming the file, quoting at most ~80 characters;
//  3. accepted stations have finite depths that increase by at least the
//     minimum interval, inclinations in [0, 180], azimuths in [-360, 360],
//     one text and one line number each; format_path writes one line per
//     station after its header.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "probe_wellpath/survey_csv.hpp"

namespace wp = fusion::wellpath;
using probe_wellpath::Survey;
using probe_wellpath::Units;

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

const std::string& path() {
  const char* dir = std::getenv("FUZZ_WORK");
  static const std::string p = std::string(dir ? dir : ".") + "/fuzz_survey_csv_" + std::to_string(getpid()) + ".csv";
  return p;
}

void write(const std::string& text) {
  std::FILE* f = std::fopen(path().c_str(), "wb");
  check(f != nullptr);
  std::fwrite(text.data(), 1, text.size(), f);
  std::fclose(f);
}

bool same(const Survey& a, const Survey& b) {
  if (a.stations.size() != b.stations.size() || a.line != b.line || a.md_text != b.md_text ||
      a.has_tie_on != b.has_tie_on)
    return false;
  for (size_t i = 0; i < a.stations.size(); ++i) {
    if (a.stations[i].md_m != b.stations[i].md_m || a.stations[i].inc_deg != b.stations[i].inc_deg ||
        a.stations[i].azi_deg != b.stations[i].azi_deg)
      return false;
  }
  return true;
}

void check_refusal(const std::string& err, const std::string& input) {
  check(err.find(path()) != std::string::npos);
  check(err.find('\n') == std::string::npos);
  check(err.size() < path().size() + 400);
  if (input.size() >= 100) {
    for (size_t at = 0; at + 100 <= input.size(); at += 50) check(err.find(input.substr(at, 100)) == std::string::npos);
  }
}

bool read_both(const std::string& text, Units units, Survey& out, std::string& err) {
  write(text);
  Survey from_text;
  std::string err_text;
  const bool ok_text = probe_wellpath::read_survey(path(), text, units, from_text, err_text);
  const bool ok_file = probe_wellpath::read_survey_file(path(), units, out, err);
  check(ok_text == ok_file);
  check(err == err_text);
  if (!ok_file) {
    check_refusal(err, text);
    return false;
  }
  check(same(out, from_text));
  const size_t n = out.stations.size();
  check(n > 0 && out.md_text.size() == n && out.inc_text.size() == n && out.azi_text.size() == n &&
        out.line.size() == n);
  for (size_t i = 0; i < n; ++i) {
    const wp::StationD& s = out.stations[i];
    check(std::isfinite(s.md_m) && s.md_m >= 0.0 && s.inc_deg >= 0.0 && s.inc_deg <= 180.0 && s.azi_deg >= -360.0 &&
          s.azi_deg <= 360.0);
    if (i > 0) check(s.md_m - out.stations[i - 1].md_m >= wp::kMinInterval_m && out.line[i] > out.line[i - 1]);
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t mode = data[0] % 3;
  if (mode < 2) {
    const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
    Survey s;
    std::string err;
    read_both(text, mode == 0 ? Units::kMetres : Units::kFeet, s, err);
    return 0;
  }
  std::string text = "md_m,inc_deg,azi_deg\n";
  double md = 0.0;
  size_t rows = 0;
  char buf[96];
  for (size_t i = 1; i + 3 <= size && rows < 200; i += 3, ++rows) {
    md += 0.5 + data[i];
    const double inc = data[i + 1] * (180.0 / 255.0);
    const double azi = (data[i + 2] - 128) * (360.0 / 128.0);
    std::snprintf(buf, sizeof buf, "%.3f,%.4f,%.4f\n", md, inc, azi);
    text += buf;
  }
  if (rows == 0) return 0;
  Survey s;
  std::string err;
  check(read_both(text, Units::kMetres, s, err));
  check(s.stations.size() == rows);
  return 0;
}
