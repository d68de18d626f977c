// Survey CSV reading and path writing for probe-wellpath (host-only).
#include "probe_wellpath/survey_csv.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "probe/line_source.hpp"
#include "probe/number_text.hpp"

namespace probe_wellpath {

namespace wp = fusion::wellpath;

namespace {

std::string trim(const std::string& s) {
  const char* ws = " \t\r";
  const auto b = s.find_first_not_of(ws);
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) cells.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

/// A whole-cell finite number (no trailing text, no nan/inf).
bool parse_number(const std::string& cell, double& v) {
  if (cell.empty()) return false;
  errno = 0;
  char* end = nullptr;
  v = std::strtod(cell.c_str(), &end);
  if (end == cell.c_str() || *end != '\0' || errno == ERANGE) return false;
  return std::isfinite(v);
}

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string where(const std::string& path, int line) { return path + ":" + std::to_string(line) + ": "; }

}  // namespace

const char* suffix(Units u) { return u == Units::kFeet ? "ft" : "m"; }

wp::Position default_tie_on(const wp::StationD& first) { return {0.0, 0.0, first.md_m}; }

namespace {

// The walk both readers share: `next(raw)` hands out the file's lines one at
// a time (false at the end), and each is checked as it comes.
template <typename NextLine>
bool read_lines(const std::string& path, Units units, Survey& out, std::string& err, NextLine&& next) {
  out = Survey{};
  const double to_m = units == Units::kFeet ? kFootM : 1.0;
  const std::string u = suffix(units);
  const std::string md_col = "md_" + u;
  const std::string tie_cols[3] = {"north_" + u, "east_" + u, "tvd_" + u};

  std::string raw;
  int line_no = 0;
  std::vector<std::string> header;
  int header_line = 0;
  int idx_md = -1, idx_inc = -1, idx_azi = -1, idx_tie[3] = {-1, -1, -1};

  while (next(raw)) {
    ++line_no;
    if (line_no == 1 && raw.size() >= 3 && raw.compare(0, 3, "\xEF\xBB\xBF") == 0) raw.erase(0, 3);
    const std::string line = trim(raw);
    if (line.empty() || line[0] == '#') continue;  // blank and comment lines
    const std::vector<std::string> cells = split(line);

    if (header.empty()) {
      header = cells;
      header_line = line_no;
      for (std::size_t i = 0; i < header.size(); ++i) {
        const std::string& h = header[i];
        for (std::size_t j = 0; j < i; ++j) {
          if (header[j] == h && !h.empty()) {
            err = where(path, line_no) + "column " + probe::quote_text(h) + " appears twice in the header";
            return false;
          }
        }
        const int k = static_cast<int>(i);
        if (h == md_col) idx_md = k;
        if (h == "inc_deg") idx_inc = k;
        if (h == "azi_deg") idx_azi = k;
        for (int t = 0; t < 3; ++t)
          if (h == tie_cols[t]) idx_tie[t] = k;
      }
      if (idx_md < 0) {
        const std::string other = units == Units::kFeet ? "md_m" : "md_ft";
        bool has_other = false;
        for (const auto& h : header) has_other |= h == other;
        err = where(path, line_no) + "missing column " + md_col +
              (has_other ? std::string(" (found ") + other + ": use --units " +
                               (units == Units::kFeet ? "m" : "ft") + ")"
                         : std::string(" (header must name md_") + u + ",inc_deg,azi_deg)");
        return false;
      }
      if (idx_inc < 0 || idx_azi < 0) {
        err = where(path, line_no) + "missing column " + (idx_inc < 0 ? "inc_deg" : "azi_deg") +
              " (header must name " + md_col + ",inc_deg,azi_deg)";
        return false;
      }
      const int n_tie = (idx_tie[0] >= 0) + (idx_tie[1] >= 0) + (idx_tie[2] >= 0);
      if (n_tie != 0 && n_tie != 3) {
        err = where(path, line_no) + "a tie-on needs all of " + tie_cols[0] + "," + tie_cols[1] + "," +
              tie_cols[2] + " (only some are in the header)";
        return false;
      }
      out.has_tie_on = n_tie == 3;
      continue;
    }

    if (cells.size() != header.size()) {
      err = where(path, line_no) + "expected " + std::to_string(header.size()) + " columns (as the header), found " +
            std::to_string(cells.size());
      return false;
    }
    double md = 0, inc = 0, azi = 0;
    const auto number = [&](int idx, double& v) {
      if (parse_number(cells[static_cast<std::size_t>(idx)], v)) return true;
      const std::string& c = cells[static_cast<std::size_t>(idx)];
      err = where(path, line_no) + (c.empty() ? "empty " + header[static_cast<std::size_t>(idx)]
                                              : "bad number '" + probe::quote_text(c) + "' in column " +
                                                    header[static_cast<std::size_t>(idx)]);
      return false;
    };
    if (!number(idx_md, md) || !number(idx_inc, inc) || !number(idx_azi, azi)) return false;
    if (!(inc >= 0.0 && inc <= 180.0)) {
      err = where(path, line_no) + "inc_deg " + fmt(inc) + " outside [0, 180]";
      return false;
    }
    if (!(azi >= -360.0 && azi <= 360.0)) {
      err = where(path, line_no) + "azi_deg " + fmt(azi) + " outside [-360, 360]";
      return false;
    }
    const double md_m = md * to_m;
    if (!(std::fabs(md_m) <= wp::kMaxDepth_m)) {
      err = where(path, line_no) + md_col + " " + fmt(md) + " beyond the supported ±" + fmt(wp::kMaxDepth_m / to_m) +
            " " + u;
      return false;
    }
    // Measured depth is the length along the hole from the depth datum: a
    // negative one is a sign error in the file, not a station above it.
    if (md_m < 0.0) {
      err = where(path, line_no) + md_col + " " + fmt(md) + " is negative (measured depth is >= 0)";
      return false;
    }
    if (!out.stations.empty()) {
      const wp::StationD& prev = out.stations.back();
      const int prev_line = out.line.back();
      if (md_m == prev.md_m) {
        err = where(path, line_no) + "duplicate depth " + md_col + " " + fmt(md) + " (also on line " +
              std::to_string(prev_line) + ")";
        return false;
      }
      if (md_m < prev.md_m) {
        err = where(path, line_no) + "depths not increasing: " + md_col + " " + fmt(md) + " after " +
              fmt(prev.md_m / to_m) + " on line " + std::to_string(prev_line);
        return false;
      }
      if (md_m - prev.md_m < wp::kMinInterval_m) {
        err = where(path, line_no) + md_col + " " + fmt(md) + " less than 0.1 mm after line " +
              std::to_string(prev_line) + " (treated as a duplicate depth)";
        return false;
      }
    }
    if (out.stations.empty() && out.has_tie_on) {
      double v[3];
      for (int t = 0; t < 3; ++t) {
        const std::string& c = cells[static_cast<std::size_t>(idx_tie[t])];
        if (!parse_number(c, v[t])) {
          err = where(path, line_no) + "the first row is the tie-on: " + tie_cols[t] +
                (c.empty() ? " is empty" : " '" + probe::quote_text(c) + "' is not a number");
          return false;
        }
        if (!(std::fabs(v[t] * to_m) <= 10.0 * wp::kMaxDepth_m)) {
          err = where(path, line_no) + "tie-on " + tie_cols[t] + " " + fmt(v[t]) + " out of range";
          return false;
        }
      }
      out.tie_on = {v[0] * to_m, v[1] * to_m, v[2] * to_m};
    }
    out.stations.push_back(wp::StationD{md_m, inc, azi});
    out.md_text.push_back(cells[static_cast<std::size_t>(idx_md)]);
    out.inc_text.push_back(cells[static_cast<std::size_t>(idx_inc)]);
    out.azi_text.push_back(cells[static_cast<std::size_t>(idx_azi)]);
    out.line.push_back(line_no);
  }
  if (header.empty()) {
    err = path + ": empty file (expected a header " + md_col + ",inc_deg,azi_deg and survey rows)";
    return false;
  }
  if (out.stations.empty()) {
    err = where(path, header_line) + "no survey stations after the header";
    return false;
  }
  return true;
}

}  // namespace

bool read_survey(const std::string& path, const std::string& text, Units units, Survey& out,
                 std::string& err) {
  size_t at = 0;
  return read_lines(path, units, out, err, [&](std::string& raw) {
    if (at >= text.size()) return false;
    const size_t nl = text.find('\n', at);
    const size_t end = nl == std::string::npos ? text.size() : nl;
    raw.assign(text, at, end - at);
    at = end + 1;
    return true;
  });
}

bool read_survey_file(const std::string& path, Units units, Survey& out, std::string& err) {
  probe::LineSource src(kSurveyLineLimits);
  std::string why;
  if (!src.open(path, why)) {
    err = "cannot open " + path + ": " + std::strerror(src.open_errno() != 0 ? src.open_errno() : EIO);
    return false;
  }
  bool cut = false;
  const bool ok = read_lines(path, units, out, err, [&](std::string& raw) {
    if (src.read_line(raw)) return true;
    cut = !src.error().empty();
    return false;
  });
  if (cut) {
    // The rows before the refused line read fine: the refusal is the news.
    out = Survey{};
    err = where(path, static_cast<int>(src.line_number() + 1)) + src.error();
    return false;
  }
  return ok;
}

std::string format_path(const Survey& s, Units units, const std::vector<wp::PathPoint<double>>& path) {
  const bool ft = units == Units::kFeet;
  const double from_m = ft ? 1.0 / kFootM : 1.0;
  // deg/30 m → deg/100 ft: the reference length becomes 30.48 m.
  const double dls_scale = ft ? (100.0 * kFootM) / wp::kDlsLength_m : 1.0;
  std::string o = ft ? "md_ft,inc_deg,azi_deg,north_ft,east_ft,tvd_ft,dls_deg_100ft\n"
                     : "md_m,inc_deg,azi_deg,north_m,east_m,tvd_m,dls_deg_30m\n";
  char buf[160];
  for (std::size_t i = 0; i < s.stations.size() && i < path.size(); ++i) {
    const auto& p = path[i].position;
    std::snprintf(buf, sizeof buf, ",%.9f,%.9f,%.9f,%.6f\n", p.north_m * from_m, p.east_m * from_m, p.tvd_m * from_m,
                  path[i].dls_deg_30m * dls_scale);
    o += s.md_text[i] + "," + s.inc_text[i] + "," + s.azi_text[i] + buf;
  }
  return o;
}

}  // namespace probe_wellpath
