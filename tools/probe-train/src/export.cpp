// Generated C++ tables and .fis export (formats: anfis/README.md).
#include "probe_train/export.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace probe_train {

namespace {

std::string g9(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(static_cast<float>(v)));
  return buf;
}
// Shortest decimal (9 to 17 digits) that reads back as exactly the float's
// value in double: fuzzylite (double) then evaluates the very parameters the
// probe's float tables hold.
std::string exact(double v) {
  const double f = static_cast<double>(static_cast<float>(v));
  char buf[64];
  for (int p = 9; p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, f);
    if (std::strtod(buf, nullptr) == f) break;
  }
  return buf;
}
std::string g6(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
std::string gshort(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

}  // namespace

bool valid_name(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  if (name[0] >= '0' && name[0] <= '9') return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
}

std::string float_literal(double v) {
  std::string s = g9(v);
  if (s == "inf" || s == "-inf" || s == "nan" || s == "-nan") return "0.0f";  // never written: tables are finite
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s + "f";
}

std::string canonical_command(const FitSpec& spec) {
  std::ostringstream o;
  const bool grid = spec.structure.method == Method::kGrid;
  o << "probe-train fit --data " << spec.data << " --inputs " << join(spec.inputs, ",") << " --target " << spec.target
    << " --method " << (grid ? "grid" : "cluster");
  if (grid) {
    if (spec.structure.mfs_per_input > 0) o << " --mfs " << spec.structure.mfs_per_input;
    else o << " --rules " << spec.structure.rules;
  } else {
    const ClusterOptions& c = spec.structure.cluster;
    if (spec.structure.fixed_radius) o << " --radius " << gshort(c.radius);
    if (!spec.structure.fixed_radius || spec.structure.rules > 0) o << " --rules " << spec.structure.rules;
    const ClusterOptions d;
    if (c.squash != d.squash) o << " --squash " << gshort(c.squash);
    if (c.accept != d.accept) o << " --accept " << gshort(c.accept);
    if (c.reject != d.reject) o << " --reject " << gshort(c.reject);
    if (c.max_points != d.max_points) o << " --cluster-points " << c.max_points;
  }
  const TrainOptions& t = spec.train;
  const TrainOptions d;
  o << " --seed " << spec.seed << " --epochs " << t.epochs << " --patience " << t.patience;
  if (t.step != d.step) o << " --step " << gshort(t.step);
  if (t.ridge != d.ridge) o << " --ridge " << gshort(t.ridge);
  if (t.fix_premise) o << " --fix-premise";
  if (t.fixed_slope > 0.0) o << " --fixed-slope " << gshort(t.fixed_slope);
  if (spec.coverage.enabled()) {
    std::vector<std::string> cells;
    for (int c : spec.coverage.cells) cells.push_back(std::to_string(c));
    o << " --coverage-cells " << join(cells, ",");
    if (!spec.coverage.circular.empty()) o << " --circular " << join(spec.coverage.circular, ",");
    o << " --coverage-min-rows " << spec.coverage.min_rows;
  }
  o << " --name " << spec.name;
  return o.str();
}

CallCost call_cost(int inputs, int mfs, int rules, bool slope2) {
  // Counted in anfis/src/membership.cpp and anfis/include/anfis/sugeno.hpp:
  // per MF 3 (u, u^2) + 39 (bell: log2, exp2, 1/(1+t), compares) = 42 with 2
  // divisions, or with b == 2 3 + 2 (v*v, 1+) = 5 and the divisions moved to
  // the rules: 1/prod(1 + v^2), one per rule when there are no more rules
  // than MFs (one per MF otherwise); per rule 2N mul + N+2 add + 1
  // (normalise); per input 5 compares (finite, clamp); 5 at the end
  // (division, guards).
  CallCost c;
  const long per_mf = slope2 ? 5L : 42L;
  const long slope2_divisions = rules <= mfs ? rules : mfs;
  c.flops = per_mf * mfs + static_cast<long>(rules) * (3L * inputs + 3L) + 5L * inputs + 5L +
            (slope2 ? slope2_divisions : 0L);
  c.divisions = (slope2 ? slope2_divisions : 2L * mfs) + 1L;
  return c;
}

FitOutcome fit(const FitSpec& spec, const std::string& base_dir, const Progress& progress) {
  if (!valid_name(spec.name)) throw Error("--name '" + spec.name + "' is not a C identifier (letters, digits, _)");
  FitOutcome out;
  out.data = load_data(spec.data, spec.inputs, spec.target, base_dir);
  const auto n_in = static_cast<long long>(spec.inputs.size());
  long long rules = spec.structure.rules;
  if (spec.structure.method == Method::kGrid && spec.structure.mfs_per_input > 0) {
    rules = 1;
    for (long long j = 0; j < n_in; ++j) rules *= spec.structure.mfs_per_input;
  }
  const long long params = std::max(1LL, rules) * (n_in + 1);
  // At least 2 training rows per consequent parameter, and 12 rows in all.
  const long long min_train = std::max(10LL, 2 * params);
  const long long min_rows = std::max(12LL, (min_train * 6 + 4) / 5);
  check_usable(out.data, static_cast<Eigen::Index>(min_rows));
  const Split split = split_5to1(out.data.rows(), spec.seed);
  const Dataset tr = subset(out.data, split.train), va = subset(out.data, split.validation);
  check_usable(tr, 1);
  out.train_rows = tr.rows();
  out.validation_rows = va.rows();
  const Normaliser nz = make_normaliser(tr);
  StructureOptions so = spec.structure;
  so.seed = spec.seed;
  Fis init = initial_structure(tr, nz, so, &out.structure);
  if (tr.rows() < 2LL * init.rules() * (n_in + 1)) {
    throw Error("too few rows in '" + out.data.source + "': " + std::to_string(tr.rows()) + " training rows for " +
                std::to_string(init.rules() * (n_in + 1)) + " consequent parameters (need twice as many)");
  }
  out.result = train(init, nz, tr, va, spec.train, progress);
  out.result.fis.name = spec.name;
  return out;
}

std::string header_text(const FitSpec& spec, const FitOutcome& out) {
  const Fis& f = out.result.fis;
  const int n = f.inputs(), m = f.mfs(), r = f.rules();
  bool slope2 = true;
  for (const BellD& b : f.mf) slope2 = slope2 && static_cast<float>(b.b) == 2.0f;
  const CallCost cost = call_cost(n, m, r, slope2);
  std::ostringstream o;
  o << "// Generated by probe-train \u2014 do not edit.\n";
  o << "// Command: " << canonical_command(spec) << "\n";
  o << "// Data: " << out.data.source << " (" << out.data.rows() << " rows, fnv1a64 " << out.data.fingerprint
    << "); inputs " << join(f.input_names, ", ") << "; target " << f.output_name << "\n";
  o << "// Split: 5:1 training/validation, rows shuffled with seed " << spec.seed << ": " << out.train_rows
    << " training, " << out.validation_rows << " validation\n";
  o << "// Structure: " << out.structure.description << " -> " << r << " rules, " << m << " membership functions\n";
  o << "// Training: Jang's hybrid learning (least squares + gradient descent, initial step " << gshort(spec.train.step)
    << "), best epoch " << out.result.best_epoch << " of " << out.result.epochs_run << " (" << out.result.stop_reason
    << ")\n";
  o << "// Training RMSE: " << g6(out.result.train_rmse) << "; validation RMSE: " << g6(out.result.validation_rmse)
    << " (float parameters, target units)\n";
  o << "// Trained range:";
  for (int j = 0; j < n; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    o << (j ? ", " : " ") << f.input_names[uj] << " [" << g9(f.in_min[uj]) << ", " << g9(f.in_max[uj]) << "]";
  }
  o << "; target " << f.output_name << " [" << g9(f.out_min) << ", " << g9(f.out_max) << "], fallback (training mean) "
    << g9(f.fallback) << "\n";
  o << "// Cost per call: " << m << (slope2 ? " bell MFs with b = 2" : " bell MFs") << " + " << r << " rules = ~"
    << cost.flops << " float operations, " << cost.divisions << " of them divisions (anfis/README.md)\n";
  o << "#pragma once\n\n#include \"anfis/sugeno.hpp\"\n\nnamespace anfis::models {\n\n";
  const std::string tn = spec.name + "_table";
  o << "/// " << spec.name << ": " << f.output_name << " = f(" << join(f.input_names, ", ")
    << "), first-order Sugeno ANFIS, generalized bell MFs (thesis §4.1.2).\n";
  o << "inline constexpr anfis::Table<" << n << ", " << m << ", " << r << "> " << tn << "{\n";
  o << "    .in_min = {{";
  for (int j = 0; j < n; ++j) o << (j ? ", " : "") << float_literal(f.in_min[static_cast<std::size_t>(j)]);
  o << "}},\n    .in_max = {{";
  for (int j = 0; j < n; ++j) o << (j ? ", " : "") << float_literal(f.in_max[static_cast<std::size_t>(j)]);
  o << "}},\n    .mf = {{\n        // input, a, b, c: mu = 1/(1+|(x-c)/a|^(2b))\n";
  for (int k = 0; k < m; ++k) {
    const BellD& b = f.mf[static_cast<std::size_t>(k)];
    o << "        {" << b.input << ", " << float_literal(b.a) << ", " << float_literal(b.b) << ", " << float_literal(b.c)
      << "},  // in" << b.input + 1 << "mf" << f.local_index(k) << " (" << f.input_names[static_cast<std::size_t>(b.input)]
      << ")\n";
  }
  // A clustered model's grid is one call (anfis::one_mf_per_rule), any
  // other is listed rule by rule.
  bool one_mf_per_rule = m == n * r;
  for (int i = 0; i < r; ++i) {
    for (int j = 0; j < n; ++j) {
      one_mf_per_rule = one_mf_per_rule && f.antecedent[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] == j * r + i;
    }
  }
  if (one_mf_per_rule) {
    o << "    }},\n    .antecedent = anfis::one_mf_per_rule<" << n << ", " << r << ">(),  // rule i: MF i of every input\n";
  } else {
    o << "    }},\n    .antecedent = {{\n";
    for (int i = 0; i < r; ++i) {
      o << "        {{";
      for (int j = 0; j < n; ++j) o << (j ? ", " : "") << f.antecedent[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      o << "}},  // rule " << i + 1 << "\n";
    }
    o << "    }},\n";
  }
  o << "    .consequent = {{\n        // ";
  for (int j = 0; j < n; ++j) o << "p_" << f.input_names[static_cast<std::size_t>(j)] << ", ";
  o << "r: f = sum p x + r\n";
  for (int i = 0; i < r; ++i) {
    o << "        {{";
    for (int j = 0; j <= n; ++j) o << (j ? ", " : "") << float_literal(f.consequent(i, j));
    o << "}},  // rule " << i + 1 << "\n";
  }
  o << "    }},\n    .fallback = " << float_literal(f.fallback) << ",\n};\n\n";
  o << "inline constexpr anfis::Model " << spec.name << "{" << tn << "};\n";
  o << "static_assert(" << spec.name << ".valid(), \"" << spec.name << ": table outside what anfis::valid() accepts\");\n\n";
  o << "}  // namespace anfis::models\n";
  return o.str();
}

namespace {

// One input's cells as the probe computes them (anfis::Coverage::cell, in
// float), so a training row's cell is the one the probe finds for it.
struct AxisF {
  float lo = 0.0f, hi = 1.0f;
  int cells = 1;
  bool circular = false;
};

long cell_of(const std::vector<AxisF>& axes, const Eigen::MatrixXd& x, Eigen::Index row) {
  long k = 0;
  for (std::size_t j = 0; j < axes.size(); ++j) {
    const AxisF& a = axes[j];
    const auto v = static_cast<float>(x(row, static_cast<Eigen::Index>(j)));
    float t = (v - a.lo) / (a.hi - a.lo);
    if (a.circular) {
      t -= std::floor(t);
    } else if (!(t >= 0.0f && t <= 1.0f)) {
      return -1;  // only by float rounding of the data's own min/max
    }
    auto i = static_cast<long>(t * static_cast<float>(a.cells));
    if (i >= a.cells) i = a.cells - 1;
    if (i < 0) i = 0;
    k = k * a.cells + i;
  }
  return k;
}

}  // namespace

std::vector<std::string> output_files(const FitSpec& spec) {
  std::vector<std::string> f = {spec.name + ".hpp", spec.name + ".fis"};
  if (spec.coverage.enabled()) f.push_back(spec.name + "_coverage.hpp");
  return f;
}

std::string coverage_text(const FitSpec& spec, const FitOutcome& out) {
  const CoverageSpec& cs = spec.coverage;
  const Dataset& d = out.data;
  const std::size_t n = spec.inputs.size();
  if (cs.cells.size() != n) {
    throw Error("--coverage-cells gives " + std::to_string(cs.cells.size()) + " cell counts for " + std::to_string(n) +
                " inputs (one per input)");
  }
  for (const std::string& c : cs.circular) {
    if (std::find(spec.inputs.begin(), spec.inputs.end(), c) == spec.inputs.end()) {
      throw Error("--circular names '" + c + "', which is not an input");
    }
  }
  long total = 1;
  for (int c : cs.cells) {
    if (c < 1 || c > 1024) throw Error("--coverage-cells: each count must be in [1, 1024]");
    total *= c;
    if (total > 4096) throw Error("--coverage-cells: at most 4096 cells in all");
  }
  std::vector<AxisF> axes(n);
  for (std::size_t j = 0; j < n; ++j) {
    AxisF& a = axes[j];
    a.cells = cs.cells[j];
    a.circular = std::find(cs.circular.begin(), cs.circular.end(), spec.inputs[j]) != cs.circular.end();
    if (a.circular) {
      a.lo = 0.0f;
      a.hi = 360.0f;
    } else {
      const auto col = d.x.col(static_cast<Eigen::Index>(j));
      a.lo = static_cast<float>(col.minCoeff());
      a.hi = static_cast<float>(col.maxCoeff());
      if (!(a.lo < a.hi)) throw Error("coverage: input '" + spec.inputs[j] + "' has no spread in float");
    }
  }
  std::vector<long> count(static_cast<std::size_t>(total), 0);
  for (Eigen::Index r = 0; r < d.rows(); ++r) {
    const long k = cell_of(axes, d.x, r);
    if (k >= 0) ++count[static_cast<std::size_t>(k)];
  }
  const std::size_t words = (static_cast<std::size_t>(total) + 31u) / 32u;
  std::vector<std::uint32_t> bits(words, 0u);
  long covered = 0;
  for (std::size_t k = 0; k < count.size(); ++k) {
    if (count[k] >= cs.min_rows) {
      bits[k / 32u] |= 1u << (k % 32u);
      ++covered;
    }
  }
  std::ostringstream o;
  o << "// Generated by probe-train \u2014 do not edit.\n";
  o << "// Command: " << canonical_command(spec) << "\n";
  o << "// Data: " << d.source << " (" << d.rows() << " rows, fnv1a64 " << d.fingerprint << "); inputs "
    << join(spec.inputs, ", ") << "\n";
  o << "// Coverage of " << spec.name << "'s training data (every row; anfis/coverage.hpp): " << covered << " of "
    << total << " cells hold at least " << cs.min_rows << " rows\n";
  o << "// Cells:";
  for (std::size_t j = 0; j < n; ++j) {
    const AxisF& a = axes[j];
    o << (j ? "; " : " ") << spec.inputs[j] << (a.circular ? " circular [" : " [") << g9(static_cast<double>(a.lo)) << ", " << g9(static_cast<double>(a.hi))
      << (a.circular ? ")" : "]") << " in " << a.cells << (a.cells == 1 ? " cell" : " cells") << " of "
      << g6(static_cast<double>(a.hi - a.lo) / a.cells);
  }
  o << "\n";
  // A map for people: the first input across, one line per cell of the
  // others (odometer order), while it stays short.
  const long lines = total / axes[0].cells;
  if (lines <= 16) {
    o << "// Map ('#' covered, '+' fewer rows, '.' none), " << spec.inputs[0] << " across:\n";
    for (long l = 0; l < lines; ++l) {
      o << "//   " << (n == 1 ? std::string("cells") : "line " + std::to_string(l + 1)) << ": ";
      for (long i = 0; i < axes[0].cells; ++i) {
        const long c = count[static_cast<std::size_t>(i * lines + l)];
        o << (c >= cs.min_rows ? '#' : (c > 0 ? '+' : '.'));
      }
      o << "\n";
    }
  }
  const std::string cn = spec.name + "_coverage";
  o << "#pragma once\n\n#include \"anfis/coverage.hpp\"\n\nnamespace anfis::models {\n\n";
  o << "/// " << cn << ": the cells of (" << join(spec.inputs, ", ") << ") where " << spec.name
    << "'s training data lie.\n";
  o << "inline constexpr anfis::Coverage<" << n << ", " << words << "> " << cn << "{\n";
  o << "    .axis = {{\n        // lo, hi, cells, circular\n";
  for (std::size_t j = 0; j < n; ++j) {
    const AxisF& a = axes[j];
    o << "        {" << float_literal(static_cast<double>(a.lo)) << ", " << float_literal(static_cast<double>(a.hi)) << ", " << a.cells << ", "
      << (a.circular ? "true" : "false") << "},  // " << spec.inputs[j] << "\n";
  }
  o << "    }},\n    .bits = {{";
  for (std::size_t w = 0; w < words; ++w) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%08xu", bits[w]);
    o << (w ? ", " : "") << buf;
  }
  o << "}},\n    .min_rows = " << cs.min_rows << ",\n};\n";
  o << "static_assert(anfis::valid(" << cn << "), \"" << cn << ": coverage outside what anfis::valid() accepts\");\n\n";
  o << "}  // namespace anfis::models\n";
  return o.str();
}

std::string fis_text(const Fis& f) {
  const int n = f.inputs(), r = f.rules();
  std::ostringstream o;
  o << "[System]\n";
  o << "Name='" << f.name << "'\n";
  o << "Type='sugeno'\n";
  o << "Version=2.0\n";
  o << "NumInputs=" << n << "\n";
  o << "NumOutputs=1\n";
  o << "NumRules=" << r << "\n";
  o << "AndMethod='prod'\n";
  o << "OrMethod='probor'\n";
  o << "ImpMethod='prod'\n";
  o << "AggMethod='sum'\n";
  o << "DefuzzMethod='wtaver'\n";
  for (int j = 0; j < n; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    o << "\n[Input" << j + 1 << "]\n";
    o << "Name='" << f.input_names[uj] << "'\n";
    o << "Range=[" << exact(f.in_min[uj]) << " " << exact(f.in_max[uj]) << "]\n";
    o << "NumMFs=" << f.mfs_of_input(j) << "\n";
    for (int k = 0; k < f.mfs(); ++k) {
      const BellD& b = f.mf[static_cast<std::size_t>(k)];
      if (b.input != j) continue;
      const int l = f.local_index(k);
      o << "MF" << l << "='in" << j + 1 << "mf" << l << "':'gbellmf',[" << exact(b.a) << " " << exact(b.b) << " " << exact(b.c)
        << "]\n";
    }
  }
  o << "\n[Output1]\n";
  o << "Name='" << f.output_name << "'\n";
  o << "Range=[" << exact(f.out_min) << " " << exact(f.out_max) << "]\n";
  o << "NumMFs=" << r << "\n";
  for (int i = 0; i < r; ++i) {
    o << "MF" << i + 1 << "='out1mf" << i + 1 << "':'linear',[";
    for (int j = 0; j <= n; ++j) o << (j ? " " : "") << exact(f.consequent(i, j));
    o << "]\n";
  }
  o << "\n[Rules]\n";
  for (int i = 0; i < r; ++i) {
    for (int j = 0; j < n; ++j) {
      o << (j ? " " : "") << f.local_index(f.antecedent[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]);
    }
    o << ", " << i + 1 << " (1) : 1\n";
  }
  return o.str();
}

}  // namespace probe_train
