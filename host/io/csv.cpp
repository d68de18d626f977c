#include "probe/csv.hpp"

#include "probe/line_source.hpp"
#include "probe/number_text.hpp"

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

// Reads the header line into `line` and checks that it starts with
// `expected`; `got` is the header without a BOM and trailing blanks.
bool check_header(const std::string& path, LineSource& src, const char* expected, size_t columns,
                  bool allow_extra, std::string& line, std::string_view& got, CsvError& err) {
  if (!src.read_line(line)) {
    err.message = where(path, 1) + (src.error().empty() ? "empty file (expected the header '" +
                                                              std::string(expected) + "')"
                                                        : src.error());
    return false;
  }
  got = trim(line);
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
                    (i < g.size() ? quote_text(g[i]) : std::string("(missing)")) +
                    "', expected '" + std::string(w[i]) + "'";
    } else {
      err.message = where(path, 1) + "header has extra columns after " + std::to_string(columns);
    }
    return false;
  }
  return true;
}

// The sample header's name of column i (0-based).
std::string sample_column_name(size_t i) {
  std::vector<std::string_view> names;
  split(kSampleHeader, names);
  return i < names.size() ? std::string(names[i]) : "#" + std::to_string(i + 1);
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
      err.message = where(path, line_no) + "column " + sample_column_name(first + i) +
                    " is not a finite number: '" + quote_text(trim(cells[first + i])) + "'";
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

}  // namespace

namespace {

// The walk both readers share: open (plain or gzip), check that the header
// starts with `header`, let `on_header` read the rest of it and say how many
// cells a row must have, split each non-empty line, require that many cells,
// hand them to `parse_row`, and at the end check for read errors (a
// truncated gzip) and an empty file.
template <typename OnHeader, typename ParseRow>
bool read_rows(const std::string& path, const char* header, size_t min_columns, CsvError& err,
               OnHeader&& on_header, ParseRow&& parse_row) {
  LineSource src;
  if (!src.open(path, err.message)) return false;
  std::string line;
  std::string_view got;
  if (!check_header(path, src, header, min_columns, true, line, got, err)) return false;
  size_t columns = min_columns;
  if (!on_header(got, columns)) return false;
  std::vector<std::string_view> cells;
  size_t line_no = 1;
  size_t rows = 0;
  // A bad row in a gzip file may be the first sign of corrupt data (the
  // CRC-32 is at the end): read on, and report the corruption if it is.
  auto bad_row = [&]() {
    if (!src.gzip()) return false;
    std::string rest;
    while (src.read_line(rest)) {
    }
    if (!src.error().empty()) err.message = path + ": " + src.error() + "; line " + std::to_string(line_no) +
                                            " read as: " + err.message.substr(where(path, line_no).size());
    return false;
  };
  while (src.read_line(line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    split(line, cells);
    if (cells.size() < columns) {
      err.message = where(path, line_no) + "has " + std::to_string(cells.size()) + " columns, expected " +
                    std::to_string(columns) + " (truncated row?)";
      return bad_row();
    }
    if (!parse_row(line_no, cells)) return bad_row();
    ++rows;
  }
  if (!src.error().empty()) {
    err.message = where(path, line_no + 1) + src.error();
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
  return read_sample_csv(path, rows, err, SampleTimeLimits{});
}

bool read_sample_csv(const std::string& path, std::vector<SampleRow>& rows, CsvError& err,
                     const SampleTimeLimits& limits) {
  rows.clear();
  return read_rows(path, kSampleHeader, kSampleColumns, err, [](std::string_view, size_t&) { return true; },
                   [&](size_t line_no, const std::vector<std::string_view>& cells) {
    SampleRow r;
    if (!parse_number(cells[0], r.t_s)) {
      err.message = where(path, line_no) + "t_s is not a finite number: '" + quote_text(trim(cells[0])) + "'";
      return false;
    }
    if (!rows.empty() && !(r.t_s > rows.back().t_s)) {
      err.message = where(path, line_no) + "time does not increase (t_s " + quote_text(trim(cells[0])) +
                    " after " + std::to_string(rows.back().t_s) + ")";
      return false;
    }
    if (!(std::fabs(r.t_s) <= kMaxSampleTimeS)) {
      err.message = where(path, line_no) + "t_s " + quote_text(trim(cells[0])) + " is beyond +-" +
                    limit_text(kMaxSampleTimeS) + " s";
      return false;
    }
    if (!rows.empty() && r.t_s - rows.back().t_s > limits.max_gap_s) {
      err.message = where(path, line_no) + "t_s " + quote_text(trim(cells[0])) + " comes " +
                    limit_text(r.t_s - rows.back().t_s) + " s after the row before, a gap longer than " +
                    limit_text(limits.max_gap_s) + " s (--max-gap)";
      return false;
    }
    if (rows.empty() && limits.first_row_from_zero && !(r.t_s >= 0.0 && r.t_s <= limits.max_gap_s)) {
      err.message = where(path, line_no) + "the first t_s " + quote_text(trim(cells[0])) +
                    " is not in [0, " + limit_text(limits.max_gap_s) +
                    "] s: the simulated probe powers on just before t = 0 and would tick through the gap (--max-gap)";
      return false;
    }
    if (!parse_unit(path, line_no, cells, 1, 'a', r.a, err)) return false;
    if (!parse_unit(path, line_no, cells, 11, 'b', r.b, err)) return false;
    if (!trim(cells[21]).empty()) {
      double md = 0.0;
      if (!parse_number(cells[21], md)) {
        err.message = where(path, line_no) + "md_m is not a finite number: '" + quote_text(trim(cells[21])) + "'";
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
  // The layout after the contract's nine columns, from the header: the tool
  // file's toolface_deg,valid, then the dyn extension columns, each read only
  // where the header names it right there (other extra columns stay ignored).
  bool tool_form = false, dyn_cols = false;
  size_t dyn_first = kTruthColumns;
  std::vector<std::string> names;  // header names of the columns read, for errors
  auto on_header = [&](std::string_view got, size_t& columns) {
    std::vector<std::string_view> h;
    split(got, h);
    auto named = [&](size_t at, const char* list) {
      std::vector<std::string_view> want;
      split(list, want);
      for (size_t i = 0; i < want.size(); ++i) {
        if (at + i >= h.size() || trim(h[at + i]) != want[i]) return false;
      }
      return true;
    };
    size_t at = kTruthColumns;
    if (at < h.size() && trim(h[at]) == "toolface_deg") {
      if (!named(at, kTruthToolHeader)) {
        err.message = where(path, 1) + "header column " + std::to_string(at + 2) + " is '" +
                      (at + 1 < h.size() ? std::string(trim(h[at + 1])) : std::string("(missing)")) +
                      "', expected 'valid' (a tool file has toolface_deg,valid after b_d_m)";
        return false;
      }
      tool_form = true;
      at += 2;
    }
    if (named(at, kTruthDynHeader)) {
      dyn_cols = true;
      dyn_first = at;
      at += 6;
    }
    columns = at;
    for (size_t i = 0; i < at; ++i) names.emplace_back(trim(h[i]));
    return true;
  };
  auto bad_number = [&](size_t line_no, const std::vector<std::string_view>& cells, size_t i) {
    err.message = where(path, line_no) + "column " + names[i] + " is not a finite number: '" +
                  quote_text(trim(cells[i])) + "'";
    return false;
  };
  // Angles are degrees; a writer may not wrap them, but beyond one turn
  // either way the cell is not an angle (1e308 would pass as one).
  auto bad_angle = [&](size_t line_no, const std::vector<std::string_view>& cells, size_t i, double v) {
    if (v >= -360.0 && v <= 360.0) return false;
    err.message = where(path, line_no) + "column " + names[i] + " " + quote_text(trim(cells[i])) +
                  " is outside [-360, 360] deg";
    return true;
  };
  return read_rows(path, kTruthHeader, kTruthColumns, err, on_header,
                   [&](size_t line_no, const std::vector<std::string_view>& cells) {
    TruthRow r;
    r.tool_form = tool_form;
    double* head[3] = {&r.t_s, &r.azimuth_deg, &r.inclination_deg};
    for (size_t i = 0; i < 3; ++i) {
      if (!parse_number(cells[i], *head[i])) return bad_number(line_no, cells, i);
      if (i > 0 && bad_angle(line_no, cells, i, *head[i])) return false;
    }
    // Positions: all three cells of a unit empty = unknown (not scored).
    for (size_t u = 0; u < 2; ++u) {
      const size_t first = 3 + 3 * u;
      std::array<double, 3>& p = u == 0 ? r.a_ned_m : r.b_ned_m;
      size_t empty = 0;
      for (size_t i = 0; i < 3; ++i) empty += trim(cells[first + i]).empty() ? 1u : 0u;
      if (empty == 3) {
        r.have_position[u] = false;
        continue;
      }
      if (empty != 0) {
        size_t i = 0;
        while (!trim(cells[first + i]).empty()) ++i;
        err.message = where(path, line_no) + "column " + names[first + i] + " is empty but not the other " +
                      "position cells of unit " + (u == 0 ? "a" : "b") + " (all three empty = unknown)";
        return false;
      }
      for (size_t i = 0; i < 3; ++i) {
        if (!parse_number(cells[first + i], p[i])) return bad_number(line_no, cells, first + i);
      }
    }
    if (tool_form) {
      if (!parse_number(cells[kTruthColumns], r.toolface_deg)) return bad_number(line_no, cells, kTruthColumns);
      if (bad_angle(line_no, cells, kTruthColumns, r.toolface_deg)) return false;
      const std::string_view v = trim(cells[kTruthColumns + 1]);
      if (v != "0" && v != "1") {
        err.message = where(path, line_no) + "column valid is not 0 or 1: '" + std::string(v) + "'";
        return false;
      }
      r.valid = v == "1";
    }
    if (dyn_cols) {
      // All six empty: unknown; all six numbers: known; anything else is an error.
      size_t empty = 0;
      for (size_t i = 0; i < 6; ++i) empty += trim(cells[dyn_first + i]).empty() ? 1u : 0u;
      if (empty != 6) {
        double dv[6];
        for (size_t i = 0; i < 6; ++i) {
          if (!parse_number(cells[dyn_first + i], dv[i])) return bad_number(line_no, cells, dyn_first + i);
        }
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

namespace {

// Closing is where a full disk shows: report it with the file's name.
bool commit(OutputFile& out, CsvError& err) {
  std::string why;
  if (out.commit(why)) return true;
  err.message = out.path() + ": " + why + " (disk full?)";
  return false;
}

}  // namespace

bool SampleCsvWriter::open(const std::string& path, const std::string& extra_header, CsvError& err) {
  std::string why;
  if (!out_.open(path, why)) {
    err.message = path + ": cannot create: " + why;
    return false;
  }
  std::fprintf(out_.get(), "%s%s\n", kSampleHeader, extra_header.c_str());
  return true;
}

void SampleCsvWriter::write(const SampleRow& row, const std::string& extra_cells) {
  if (!out_) return;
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
  std::fwrite(s.data(), 1, s.size(), out_.get());
}

bool SampleCsvWriter::close(CsvError& err) { return commit(out_, err); }

bool TruthCsvWriter::open(const std::string& path, CsvError& err, bool with_dyn, bool tool_form) {
  with_dyn_ = with_dyn;
  tool_form_ = tool_form;
  std::string why;
  if (!out_.open(path, why)) {
    err.message = path + ": cannot create: " + why;
    return false;
  }
  std::string header = kTruthHeader;
  if (tool_form_) header += std::string(",") + kTruthToolHeader;
  if (with_dyn_) header += std::string(",") + kTruthDynHeader;
  std::fprintf(out_.get(), "%s\n", header.c_str());
  return true;
}

void TruthCsvWriter::write(const TruthRow& r) {
  if (!out_) return;
  std::string s;
  s.reserve(160);
  format_number(s, r.t_s);
  for (double x : {r.azimuth_deg, r.inclination_deg}) {
    s += ',';
    format_number(s, x);
  }
  for (size_t u = 0; u < 2; ++u) {
    const std::array<double, 3>& p = u == 0 ? r.a_ned_m : r.b_ned_m;
    const bool known = r.have_position[u];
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
  std::fwrite(s.data(), 1, s.size(), out_.get());
}

bool TruthCsvWriter::close(CsvError& err) { return commit(out_, err); }

}  // namespace probe
