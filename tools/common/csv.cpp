#include "probe/csv.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string_view>

namespace probe {

const char* const kSampleHeader =
    "t_s,a_gx_dps,a_gy_dps,a_gz_dps,a_ax_g,a_ay_g,a_az_g,a_mx_mgauss,a_my_mgauss,a_mz_mgauss,"
    "a_temp_c,b_gx_dps,b_gy_dps,b_gz_dps,b_ax_g,b_ay_g,b_az_g,b_mx_mgauss,b_my_mgauss,b_mz_mgauss,"
    "b_temp_c,md_m";
const char* const kTruthHeader =
    "t_s,azimuth_deg,inclination_deg,a_n_m,a_e_m,a_d_m,b_n_m,b_e_m,b_d_m";
const char* const kTruthToolHeader = "toolface_deg,valid";
const char* const kTruthDynHeader = "a_dyn_x_g,a_dyn_y_g,a_dyn_z_g,b_dyn_x_g,b_dyn_y_g,b_dyn_z_g";

namespace {

constexpr size_t kSampleColumns = 22;
constexpr size_t kTruthColumns = 9;

// Split one line on commas into views (no allocation per cell beyond the vector).
void split(std::string_view line, std::vector<std::string_view>& cells) {
  cells.clear();
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      cells.push_back(line.substr(start));
      return;
    }
    cells.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  return s;
}

// Parse a finite number; false on garbage, trailing characters, NaN or Inf.
bool parse_number(std::string_view cell, double& out) {
  const std::string tmp(trim(cell));
  if (tmp.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(tmp.c_str(), &end);
  if (end != tmp.c_str() + tmp.size() || errno == ERANGE) return false;
  return std::isfinite(out);
}

std::string where(const std::string& path, size_t line_no) {
  return path + ":" + std::to_string(line_no) + ": ";
}

// Reads lines of any length; false at EOF.
bool read_line(std::FILE* f, std::string& line) {
  line.clear();
  int c;
  bool any = false;
  while ((c = std::fgetc(f)) != EOF) {
    any = true;
    if (c == '\n') return true;
    line.push_back(static_cast<char>(c));
  }
  return any;
}

struct FileCloser {
  std::FILE* f;
  ~FileCloser() {
    if (f) std::fclose(f);
  }
};

bool check_header(const std::string& path, std::FILE* f, const char* expected, size_t columns,
                  bool allow_extra, CsvError& err) {
  std::string line;
  if (!read_line(f, line)) {
    err.message = where(path, 1) + "empty file (expected the header '" + std::string(expected) + "')";
    return false;
  }
  std::string_view got = trim(line);
  if (got.size() >= 3 && static_cast<unsigned char>(got[0]) == 0xEF) got.remove_prefix(3);  // UTF-8 BOM
  const std::string_view want(expected);
  const bool ok = allow_extra ? (got.substr(0, want.size()) == want &&
                                 (got.size() == want.size() || got[want.size()] == ','))
                              : got == want;
  if (!ok) {
    std::vector<std::string_view> g, w;
    split(got, g);
    split(want, w);
    size_t i = 0;
    while (i < g.size() && i < w.size() && trim(g[i]) == w[i]) ++i;
    if (i < w.size()) {
      err.message = where(path, 1) + "header column " + std::to_string(i + 1) + " is '" +
                    (i < g.size() ? std::string(g[i]) : std::string("(missing)")) +
                    "', expected '" + std::string(w[i]) + "'";
    } else {
      err.message = where(path, 1) + "header has extra columns after " + std::to_string(columns);
    }
    return false;
  }
  return true;
}

bool parse_unit(const std::string& path, size_t line_no, const std::vector<std::string_view>& cells,
                size_t first, char unit, std::optional<UnitSample>& out, CsvError& err) {
  size_t empty = 0;
  for (size_t i = 0; i < 10; ++i) empty += trim(cells[first + i]).empty() ? 1u : 0u;
  if (empty == 10) {
    out.reset();
    return true;
  }
  if (empty != 0) {
    err.message = where(path, line_no) + "unit " + unit +
                  " has some columns empty and some not (all ten or none)";
    return false;
  }
  UnitSample u;
  double* dst[10] = {&u.gyro_dps[0], &u.gyro_dps[1], &u.gyro_dps[2], &u.accel_g[0],
                     &u.accel_g[1],  &u.accel_g[2],  &u.mag_mgauss[0], &u.mag_mgauss[1],
                     &u.mag_mgauss[2], &u.temp_c};
  for (size_t i = 0; i < 10; ++i) {
    if (!parse_number(cells[first + i], *dst[i])) {
      err.message = where(path, line_no) + "column " + std::to_string(first + i + 1) +
                    " is not a finite number: '" + std::string(trim(cells[first + i])) + "'";
      return false;
    }
  }
  out = u;
  return true;
}

void format_number(std::string& s, double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  s += buf;
}

// Closing is where a full disk shows: report it with the file's name.
bool close_file(std::FILE*& f, const std::string& path, CsvError& err) {
  if (!f) return true;
  const bool bad = std::ferror(f) != 0;
  const bool close_bad = std::fclose(f) != 0;
  f = nullptr;
  if (bad || close_bad) {
    err.message = path + ": write error (disk full?)";
    return false;
  }
  return true;
}

}  // namespace

namespace {

// The walk both readers share: open, check the header, split each non-empty
// line, require at least `columns` cells, hand the cells to `parse_row`, and
// at the end check for read errors and an empty file.
template <typename ParseRow>
bool read_rows(const std::string& path, const char* header, size_t columns, CsvError& err,
               ParseRow&& parse_row) {
  FileCloser fc{std::fopen(path.c_str(), "rb")};
  if (!fc.f) {
    err.message = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  if (!check_header(path, fc.f, header, columns, true, err)) return false;
  std::string line;
  std::vector<std::string_view> cells;
  size_t line_no = 1;
  size_t rows = 0;
  while (read_line(fc.f, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    split(line, cells);
    if (cells.size() < columns) {
      err.message = where(path, line_no) + "has " + std::to_string(cells.size()) + " columns, expected " +
                    std::to_string(columns) + " (truncated row?)";
      return false;
    }
    if (!parse_row(line_no, cells)) return false;
    ++rows;
  }
  if (std::ferror(fc.f)) {
    err.message = path + ": read error";
    return false;
  }
  if (rows == 0) {
    err.message = path + ": no data rows after the header";
    return false;
  }
  return true;
}

}  // namespace

bool read_sample_csv(const std::string& path, std::vector<SampleRow>& rows, CsvError& err) {
  rows.clear();
  return read_rows(path, kSampleHeader, kSampleColumns, err,
                   [&](size_t line_no, const std::vector<std::string_view>& cells) {
    SampleRow r;
    if (!parse_number(cells[0], r.t_s)) {
      err.message = where(path, line_no) + "t_s is not a finite number: '" + std::string(trim(cells[0])) + "'";
      return false;
    }
    if (!rows.empty() && !(r.t_s > rows.back().t_s)) {
      err.message = where(path, line_no) + "time does not increase (t_s " + std::string(trim(cells[0])) +
                    " after " + std::to_string(rows.back().t_s) + ")";
      return false;
    }
    if (!parse_unit(path, line_no, cells, 1, 'a', r.a, err)) return false;
    if (!parse_unit(path, line_no, cells, 11, 'b', r.b, err)) return false;
    if (!trim(cells[21]).empty()) {
      double md = 0.0;
      if (!parse_number(cells[21], md)) {
        err.message = where(path, line_no) + "md_m is not a finite number: '" + std::string(trim(cells[21])) + "'";
        return false;
      }
      r.md_m = md;
    }
    rows.push_back(r);
    return true;
  });
}

bool read_truth_csv(const std::string& path, std::vector<TruthRow>& rows, CsvError& err) {
  rows.clear();
  // The extension columns are read only when the header names them right
  // after the contract's columns (other extra columns stay ignored).
  bool dyn_cols = false;
  {
    FileCloser hc{std::fopen(path.c_str(), "rb")};
    std::string first;
    if (hc.f && read_line(hc.f, first)) {
      const std::string want = std::string(kTruthHeader) + "," + kTruthDynHeader;
      std::string_view got = trim(first);
      if (got.size() >= 3 && static_cast<unsigned char>(got[0]) == 0xEF) got.remove_prefix(3);
      dyn_cols = got.substr(0, want.size()) == want && (got.size() == want.size() || got[want.size()] == ',');
    }
  }
  return read_rows(path, kTruthHeader, kTruthColumns, err,
                   [&](size_t line_no, const std::vector<std::string_view>& cells) {
    double v[kTruthColumns];
    for (size_t i = 0; i < kTruthColumns; ++i) {
      if (!parse_number(cells[i], v[i])) {
        err.message = where(path, line_no) + "column " + std::to_string(i + 1) +
                      " is not a finite number: '" + std::string(trim(cells[i])) + "'";
        return false;
      }
    }
    TruthRow r{v[0], v[1], v[2], {v[3], v[4], v[5]}, {v[6], v[7], v[8]}};
    if (dyn_cols && cells.size() >= kTruthColumns + 6) {
      double dv[6];
      bool all = true;
      for (size_t i = 0; i < 6; ++i) all = all && parse_number(cells[kTruthColumns + i], dv[i]);
      if (all) {
        r.have_dyn = true;
        r.a_dyn_g = {dv[0], dv[1], dv[2]};
        r.b_dyn_g = {dv[3], dv[4], dv[5]};
      }
    }
    if (!rows.empty() && !(r.t_s > rows.back().t_s)) {
      err.message = where(path, line_no) + "time does not increase";
      return false;
    }
    rows.push_back(r);
    return true;
  });
}

bool SampleCsvWriter::open(const std::string& path, const std::string& extra_header, CsvError& err) {
  path_ = path;
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) {
    err.message = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  std::fprintf(f_, "%s%s\n", kSampleHeader, extra_header.c_str());
  return true;
}

void SampleCsvWriter::write(const SampleRow& row, const std::string& extra_cells) {
  if (!f_) return;
  std::string s;
  s.reserve(256);
  format_number(s, row.t_s);
  for (const auto* u : {&row.a, &row.b}) {
    if (u->has_value()) {
      const UnitSample& v = **u;
      for (double x : v.gyro_dps) { s += ','; format_number(s, x); }
      for (double x : v.accel_g) { s += ','; format_number(s, x); }
      for (double x : v.mag_mgauss) { s += ','; format_number(s, x); }
      s += ',';
      format_number(s, v.temp_c);
    } else {
      s += ",,,,,,,,,,";
    }
  }
  s += ',';
  if (row.md_m) format_number(s, *row.md_m);
  s += extra_cells;
  s += '\n';
  std::fwrite(s.data(), 1, s.size(), f_);
}

bool SampleCsvWriter::close(CsvError& err) { return close_file(f_, path_, err); }

SampleCsvWriter::~SampleCsvWriter() {
  if (f_) std::fclose(f_);
}

bool TruthCsvWriter::open(const std::string& path, CsvError& err, bool with_dyn, bool tool_form) {
  with_dyn_ = with_dyn;
  tool_form_ = tool_form;
  path_ = path;
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) {
    err.message = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  std::string header = kTruthHeader;
  if (tool_form_) header += std::string(",") + kTruthToolHeader;
  if (with_dyn_) header += std::string(",") + kTruthDynHeader;
  std::fprintf(f_, "%s\n", header.c_str());
  return true;
}

void TruthCsvWriter::write(const TruthRow& r) {
  if (!f_) return;
  std::string s;
  s.reserve(160);
  format_number(s, r.t_s);
  for (double x : {r.azimuth_deg, r.inclination_deg}) {
    s += ',';
    format_number(s, x);
  }
  for (size_t u = 0; u < 2; ++u) {
    const std::array<double, 3>& p = u == 0 ? r.a_ned_m : r.b_ned_m;
    const bool known = !tool_form_ || r.have_position[u];
    for (double x : p) {
      s += ',';
      if (known) format_number(s, x);
    }
  }
  if (tool_form_) {
    s += ',';
    format_number(s, r.toolface_deg);
    s += r.valid ? ",1" : ",0";
  }
  // Extension columns (empty cells when unknown), only when asked for.
  if (with_dyn_) {
    for (const auto* v : {&r.a_dyn_g, &r.b_dyn_g}) {
      for (double x : *v) {
        s += ',';
        if (r.have_dyn) format_number(s, x);
      }
    }
  }
  s += '\n';
  std::fwrite(s.data(), 1, s.size(), f_);
}

bool TruthCsvWriter::close(CsvError& err) { return close_file(f_, path_, err); }

TruthCsvWriter::~TruthCsvWriter() {
  if (f_) std::fclose(f_);
}

}  // namespace probe
