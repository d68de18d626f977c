// Training data: CSV reader, synthetic generators, 5:1 split.
#include "probe_train/dataset.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "probe/line_source.hpp"
#include "probe/number_text.hpp"
#include "probe_train/detmath.hpp"
#include "probe_train/fis.hpp"

namespace probe_train {

std::uint64_t Rng::below(std::uint64_t n) {
  if (n <= 1) return 0;
  // Largest multiple of n representable: draws at or above it are rejected.
  const std::uint64_t limit = (~std::uint64_t{0} / n) * n;
  for (;;) {
    const std::uint64_t v = g_();
    if (v < limit) return v % n;
  }
}

std::vector<Eigen::Index> shuffled_indices(Eigen::Index n, std::uint64_t seed) {
  std::vector<Eigen::Index> idx(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) idx[static_cast<std::size_t>(i)] = i;
  Rng rng(seed);
  for (Eigen::Index i = n - 1; i > 0; --i) {
    const auto j = static_cast<std::size_t>(rng.below(static_cast<std::uint64_t>(i) + 1));
    std::swap(idx[static_cast<std::size_t>(i)], idx[j]);
  }
  return idx;
}

std::uint64_t fnv1a64(const void* data, std::size_t n, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

namespace {

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t p = line.find(',', start);
    out.push_back(trim(line.substr(start, p == std::string::npos ? std::string::npos : p - start)));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return out;
}

void check_names(const std::vector<std::string>& inputs, const std::string& target) {
  if (inputs.empty()) throw Error("no input columns given (--inputs a,b,...)");
  if (target.empty()) throw Error("no target column given (--target y)");
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    if (inputs[i].empty()) throw Error("empty input column name in --inputs");
    for (std::size_t k = 0; k < i; ++k) {
      if (inputs[k] == inputs[i]) throw Error("input column '" + inputs[i] + "' named twice");
    }
    if (inputs[i] == target) throw Error("column '" + target + "' is both an input and the target");
  }
  if (inputs.size() > 16) throw Error("at most 16 inputs are supported");
}

// Fills a Dataset from full named columns.
Dataset pick(const std::map<std::string, std::vector<double>>& cols, const std::vector<std::string>& inputs,
             const std::string& target, const std::string& what) {
  check_names(inputs, target);
  Dataset d;
  d.input_names = inputs;
  d.target_name = target;
  auto find = [&](const std::string& name) -> const std::vector<double>& {
    auto it = cols.find(name);
    if (it == cols.end()) {
      std::string have;
      for (const auto& [k, v] : cols) have += (have.empty() ? "" : ",") + k;
      throw Error(what + " has no column '" + name + "' (columns: " + have + ")");
    }
    return it->second;
  };
  const auto n = static_cast<Eigen::Index>(find(target).size());
  d.x.resize(n, static_cast<Eigen::Index>(inputs.size()));
  d.y.resize(n);
  for (std::size_t j = 0; j < inputs.size(); ++j) {
    const auto& c = find(inputs[j]);
    for (Eigen::Index i = 0; i < n; ++i) d.x(i, static_cast<Eigen::Index>(j)) = c[static_cast<std::size_t>(i)];
  }
  const auto& t = find(target);
  for (Eigen::Index i = 0; i < n; ++i) d.y(i) = t[static_cast<std::size_t>(i)];
  return d;
}

double sinc(double u) { return std::fabs(u) < 1e-12 ? 1.0 : det::sin(u) / u; }

}  // namespace

namespace {
// A data row is a few hundred bytes; 64 KiB a line, any number of lines.
constexpr probe::LineLimits kDataLineLimits{65536, 0, false, "a training data CSV"};
}  // namespace

bool is_synthetic(const std::string& source) { return source.rfind("synthetic:", 0) == 0; }

Dataset load_csv(const std::string& path, const std::vector<std::string>& inputs, const std::string& target,
                 const std::string& display_path) {
  check_names(inputs, target);
  const std::string shown = display_path.empty() ? path : display_path;
  // Line by line (probe/line_source.hpp): a line past the limit is refused
  // after reading no further. The fingerprint is over the file's bytes.
  probe::LineSource src(kDataLineLimits);
  std::string why;
  if (!src.open(path, why)) throw Error("cannot open data file '" + shown + "'");
  std::uint64_t fingerprint = 0xcbf29ce484222325ULL;
  std::string line;
  const auto next = [&]() {
    if (!src.read_line(line)) {
      if (!src.error().empty()) {
        throw Error("data file '" + shown + "' line " + std::to_string(src.line_number() + 1) + ": " + src.error());
      }
      return false;
    }
    fingerprint = fnv1a64(line.data(), line.size(), fingerprint);
    if (src.ended_with_newline()) fingerprint = fnv1a64("\n", 1, fingerprint);
    return true;
  };
  std::vector<std::string> header;
  std::size_t line_no = 0;
  while (next()) {
    ++line_no;
    if (!trim(line).empty()) {
      header = split_commas(line);
      break;
    }
  }
  if (header.empty()) throw Error("data file '" + shown + "' is empty (expected a header row of column names)");
  std::vector<std::string> wanted = inputs;
  wanted.push_back(target);
  std::vector<std::size_t> pos;
  for (const std::string& w : wanted) {
    auto it = std::find(header.begin(), header.end(), w);
    if (it == header.end()) {
      std::string have;
      for (const auto& h : header) have += (have.empty() ? "" : ",") + h;
      throw Error("data file '" + shown + "' has no column '" + w + "' (header: " + probe::quote_text(have) + ")");
    }
    pos.push_back(static_cast<std::size_t>(it - header.begin()));
  }
  std::vector<std::vector<double>> values(wanted.size());
  while (next()) {
    ++line_no;
    if (trim(line).empty()) continue;
    const std::vector<std::string> f = split_commas(line);
    if (f.size() != header.size()) {
      throw Error("data file '" + shown + "' line " + std::to_string(line_no) + ": " + std::to_string(f.size()) +
                  " fields, the header has " + std::to_string(header.size()));
    }
    for (std::size_t k = 0; k < wanted.size(); ++k) {
      const std::string& s = f[pos[k]];
      double v = 0.0;
      const char* b = s.data();
      const char* e = s.data() + s.size();
      if (!s.empty() && *b == '+') ++b;
      auto [ptr, ec] = std::from_chars(b, e, v);
      if (s.empty() || ec != std::errc() || ptr != e) {
        throw Error("data file '" + shown + "' line " + std::to_string(line_no) + ", column '" + wanted[k] +
                    "': '" + probe::quote_text(s) + "' is not a number");
      }
      if (!std::isfinite(v)) {
        throw Error("data file '" + shown + "' line " + std::to_string(line_no) + ", column '" + wanted[k] +
                    "': " + probe::quote_text(s) + " is not finite");
      }
      values[k].push_back(v);
    }
  }
  std::map<std::string, std::vector<double>> cols;
  for (std::size_t k = 0; k < wanted.size(); ++k) cols[wanted[k]] = std::move(values[k]);
  Dataset d = pick(cols, inputs, target, "data file '" + shown + "'");
  d.source = shown;
  d.fingerprint = hex64(fingerprint);
  return d;
}

double reference_sugeno2x4(double x1, double x2);

Dataset synthetic(const std::string& spec, const std::vector<std::string>& inputs, const std::string& target) {
  if (!is_synthetic(spec)) throw Error("not a synthetic data source: '" + spec + "'");
  std::vector<std::string> parts;
  {
    std::size_t start = 0;
    for (;;) {
      const std::size_t p = spec.find(':', start);
      parts.push_back(spec.substr(start, p == std::string::npos ? std::string::npos : p - start));
      if (p == std::string::npos) break;
      start = p + 1;
    }
  }
  if (parts.size() < 2 || parts[1].empty()) throw Error("synthetic data source needs a name: synthetic:NAME[:seed=N][:n=N]");
  const std::string name = parts[1];
  std::uint64_t seed = 1;
  long long n = 1000;
  for (std::size_t i = 2; i < parts.size(); ++i) {
    const std::size_t eq = parts[i].find('=');
    const std::string key = parts[i].substr(0, eq);
    const std::string val = eq == std::string::npos ? "" : parts[i].substr(eq + 1);
    long long v = 0;
    auto [ptr, ec] = std::from_chars(val.data(), val.data() + val.size(), v);
    if (eq == std::string::npos || ec != std::errc() || ptr != val.data() + val.size() || v < 0) {
      throw Error("synthetic data source '" + spec + "': expected key=non-negative integer, found '" + parts[i] + "'");
    }
    if (key == "seed") seed = static_cast<std::uint64_t>(v);
    else if (key == "n") n = v;
    else throw Error("synthetic data source '" + spec + "': unknown key '" + key + "' (keys: seed, n)");
  }
  if (n > 10000000) throw Error("synthetic data source '" + spec + "': n is too large");
  Rng rng(seed);
  std::map<std::string, std::vector<double>> cols;
  auto& x1 = cols["x1"];
  auto& x2 = cols["x2"];
  auto& y = cols["y"];
  const auto rows = static_cast<std::size_t>(n);
  if (name == "sinc2d") {
    for (std::size_t i = 0; i < rows; ++i) {
      const double a = rng.uniform(-10.0, 10.0), b = rng.uniform(-10.0, 10.0);
      x1.push_back(a), x2.push_back(b), y.push_back(sinc(a) * sinc(b));
    }
  } else if (name == "errmodel3") {
    auto& x3 = cols["x3"];
    for (std::size_t i = 0; i < rows; ++i) {
      const double a = rng.uniform(0.0, 10.0), b = rng.uniform(0.0, 10.0), c = rng.uniform(0.0, 10.0);
      x1.push_back(a), x2.push_back(b), x3.push_back(c);
      y.push_back(2.0 * det::tanh(0.3 * a) * det::exp(-0.02 * b * b) + 0.1 * c + 0.5 * det::sin(0.5 * c));
    }
  } else if (name == "plane2d") {
    for (std::size_t i = 0; i < rows; ++i) {
      const double a = rng.uniform(-1.0, 1.0), b = rng.uniform(-1.0, 1.0);
      x1.push_back(a), x2.push_back(b), y.push_back(1.0 + 2.0 * a - 3.0 * b);
    }
  } else if (name == "sugeno2x4") {
    for (std::size_t i = 0; i < rows; ++i) {
      const double a = rng.uniform(), b = rng.uniform();
      x1.push_back(a), x2.push_back(b), y.push_back(reference_sugeno2x4(a, b));
    }
  } else if (name == "blobs4") {
    const double cx[4] = {0.2, 0.8, 0.2, 0.8}, cy[4] = {0.2, 0.2, 0.8, 0.8};
    for (std::size_t i = 0; i < rows; ++i) {
      const std::size_t k = i % 4;
      // Box-Muller with deterministic math: sd 0.03 around the blob centre.
      const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();
      const double r = 0.03 * std::sqrt(-2.0 * det::log(u1));
      x1.push_back(cx[k] + r * det::cos(6.283185307179586 * u2));
      x2.push_back(cy[k] + r * det::sin(6.283185307179586 * u2));
      y.push_back(static_cast<double>(k + 1));
    }
  } else {
    throw Error("unknown synthetic generator '" + name + "' (sinc2d, errmodel3, plane2d, sugeno2x4, blobs4)");
  }
  Dataset d = pick(cols, inputs, target, "synthetic:" + name);
  d.source = spec;
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (Eigen::Index i = 0; i < d.rows(); ++i) {
    for (Eigen::Index j = 0; j < d.inputs(); ++j) {
      const double v = d.x(i, j);
      h = fnv1a64(&v, sizeof v, h);
    }
    const double v = d.y(i);
    h = fnv1a64(&v, sizeof v, h);
  }
  d.fingerprint = hex64(h);
  return d;
}

Dataset load_data(const std::string& source, const std::vector<std::string>& inputs, const std::string& target,
                  const std::string& base_dir) {
  if (source.empty()) throw Error("no data source given (--data FILE.csv or synthetic:NAME)");
  if (is_synthetic(source)) return synthetic(source, inputs, target);
  std::filesystem::path p(source);
  if (p.is_relative() && !base_dir.empty()) p = std::filesystem::path(base_dir) / p;
  return load_csv(p.string(), inputs, target, source);
}

void check_usable(const Dataset& d, Eigen::Index min_rows) {
  if (d.rows() < min_rows) {
    throw Error("too few rows in '" + d.source + "': " + std::to_string(d.rows()) + ", this model needs at least " +
                std::to_string(min_rows));
  }
  for (Eigen::Index j = 0; j < d.inputs(); ++j) {
    const double lo = d.x.col(j).minCoeff(), hi = d.x.col(j).maxCoeff();
    if (!(hi - lo > 1e-12 * std::max(1.0, std::max(std::fabs(lo), std::fabs(hi))))) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.9g", lo);
      throw Error("input column '" + d.input_names[static_cast<std::size_t>(j)] + "' in '" + d.source +
                  "' is constant (" + buf + " on every row): it carries no information");
    }
  }
}

Split split_5to1(Eigen::Index n, std::uint64_t seed) {
  const std::vector<Eigen::Index> idx = shuffled_indices(n, seed);
  const Eigen::Index n_val = (n + 3) / 6;  // round(n/6)
  Split s;
  s.train.assign(idx.begin(), idx.end() - n_val);
  s.validation.assign(idx.end() - n_val, idx.end());
  // Keep each part in file order: the split is a set, the order is the data's.
  std::sort(s.train.begin(), s.train.end());
  std::sort(s.validation.begin(), s.validation.end());
  return s;
}

Dataset subset(const Dataset& d, const std::vector<Eigen::Index>& rows) {
  Dataset s;
  s.input_names = d.input_names;
  s.target_name = d.target_name;
  s.source = d.source;
  s.fingerprint = d.fingerprint;
  s.x.resize(static_cast<Eigen::Index>(rows.size()), d.inputs());
  s.y.resize(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t k = 0; k < rows.size(); ++k) {
    s.x.row(static_cast<Eigen::Index>(k)) = d.x.row(rows[k]);
    s.y(static_cast<Eigen::Index>(k)) = d.y(rows[k]);
  }
  return s;
}

}  // namespace probe_train
