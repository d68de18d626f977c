// probe-train command line: fit, --verify, --regenerate (see app.hpp).
#include "probe_train/app.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "probe/cli_number.hpp"
#include "probe/line_source.hpp"
#include "probe/number_text.hpp"
#include <system_error>

#include <unistd.h>

#ifndef PROBE_TRAIN_REPO_DIR
#define PROBE_TRAIN_REPO_DIR "."
#endif

namespace fs = std::filesystem;

namespace probe_train {

namespace {

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

void fail_line(const std::string& msg) { std::fprintf(stderr, "probe-train: %s\n", one_line(msg).c_str()); }

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t p = s.find(',', start);
    out.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return out;
}

struct FitArgs {
  FitSpec spec;
  std::string inputs, method = "cluster", out_dir, coverage_cells, circular;
  double radius = 0.0;
  int rules = 5, mfs = 0;
  bool quiet = false;
};

void add_fit_options(CLI::App& a, FitArgs& f, bool with_out_dir) {
  const TrainOptions dt;
  const ClusterOptions dc;
  a.add_option("--data", f.spec.data, "training data: a CSV file (header of column names) or synthetic:NAME[:seed=N][:n=N]")
      ->required();
  a.add_option("--inputs", f.inputs, "input columns, comma-separated (1..16)")->required();
  a.add_option("--target", f.spec.target, "target column")->required();
  a.add_option("--method", f.method, "initial structure: cluster (subtractive clustering) or grid (grid partition)")
      ->check(CLI::IsMember({"cluster", "grid"}))
      ->capture_default_str();
  a.add_option("--rules", f.rules, "number of rules (cluster: radius searched to give it; grid: m^N)")
      ->check(probe::cli::integer_in(1, 255))
      ->capture_default_str();
  a.add_option("--mfs", f.mfs, "grid: MFs per input (instead of --rules)")->check(probe::cli::integer_in(1, 255));
  a.add_option("--radius", f.radius, "cluster: fixed range of influence ra (normalised units) instead of searching")
      ->check(probe::cli::decimal_in(0.01, 4.0));
  a.add_option("--squash", f.spec.structure.cluster.squash, "cluster: squash factor (rb = squash * ra)")
      ->check(probe::cli::decimal_in(0.1, 10.0))
      ->default_val(dc.squash);
  a.add_option("--accept", f.spec.structure.cluster.accept, "cluster: accept ratio")->check(probe::cli::decimal_in(0.0, 1.0))->default_val(dc.accept);
  a.add_option("--reject", f.spec.structure.cluster.reject, "cluster: reject ratio")->check(probe::cli::decimal_in(0.0, 1.0))->default_val(dc.reject);
  a.add_option("--cluster-points", f.spec.structure.cluster.max_points, "cluster: at most this many rows are clustered")
      ->check(probe::cli::integer_in(10, 20000))
      ->default_val(dc.max_points);
  a.add_option("--seed", f.spec.seed, "seed of the 5:1 split (and of the clustering subset)")->default_val(1);
  a.add_option("--epochs", f.spec.train.epochs, "maximum epochs")->check(probe::cli::integer_in(1, 100000))->default_val(dt.epochs);
  a.add_option("--patience", f.spec.train.patience, "early stop after this many epochs without a better validation RMSE")
      ->check(probe::cli::integer_in(1, 100000))
      ->default_val(dt.patience);
  a.add_option("--step", f.spec.train.step, "initial gradient step size k (normalised units)")
      ->check(probe::cli::decimal_in(1e-6, 1.0))
      ->default_val(dt.step);
  a.add_option("--ridge", f.spec.train.ridge, "least-squares regularisation, relative to the mean diagonal")
      ->check(probe::cli::decimal_in(0.0, 1.0))
      ->default_val(dt.ridge);
  a.add_flag("--fix-premise", f.spec.train.fix_premise, "least squares only: keep the initial membership functions");
  a.add_option("--fixed-slope", f.spec.train.fixed_slope,
               "keep every MF's slope b at this value (a and c are still trained); 2 is the slope the probe "
               "evaluates without log2/exp2")
      ->check(probe::cli::decimal_in(0.5, 5.0));
  a.add_option("--coverage-cells", f.coverage_cells,
               "also write NAME_coverage.hpp: an occupancy grid of the data's inputs with this many cells per input "
               "(comma-separated, one per input; anfis/coverage.hpp)");
  a.add_option("--circular", f.circular,
               "coverage: inputs that are angles in degrees (comma-separated): their cells span [0, 360) and wrap");
  a.add_option("--coverage-min-rows", f.spec.coverage.min_rows, "coverage: rows a cell needs to count as covered")
      ->check(probe::cli::integer_in(1, 1000000))
      ->default_val(5);
  a.add_option("--name", f.spec.name, "model name: C identifier, file names NAME.hpp and NAME.fis")->required();
  if (with_out_dir) a.add_option("--out-dir", f.out_dir, "folder to write NAME.hpp and NAME.fis into")->required();
  a.add_flag("--quiet", f.quiet, "no progress line per epoch");
}

// Turns the parsed strings into the spec (after CLI11 has checked ranges).
void finish(CLI::App& a, FitArgs& f) {
  f.spec.inputs = split_list(f.inputs);
  StructureOptions& s = f.spec.structure;
  s.method = f.method == "grid" ? Method::kGrid : Method::kCluster;
  s.rules = f.rules;
  s.mfs_per_input = f.mfs;
  if (s.method == Method::kGrid && f.mfs > 0 && a.count("--rules") > 0) throw Error("give --rules or --mfs for a grid, not both");
  if (s.method == Method::kCluster && f.mfs > 0) throw Error("--mfs applies to --method grid only");
  if (a.count("--radius") > 0) {
    if (s.method == Method::kGrid) throw Error("--radius applies to --method cluster only");
    s.fixed_radius = true;
    s.cluster.radius = f.radius;
    if (a.count("--rules") == 0) s.rules = 0;  // as many as the radius gives
  }
  if (s.cluster.reject >= s.cluster.accept) throw Error("--reject must be below --accept");
  CoverageSpec& c = f.spec.coverage;
  if (!f.coverage_cells.empty()) {
    for (const std::string& t : split_list(f.coverage_cells)) {
      double v = 0.0;
      if (!probe::parse_decimal(t, v) || v != std::floor(v) || v < 1.0 || v > 1024.0) {
        throw Error("--coverage-cells: '" + probe::quote_text(t) + "' is not a cell count in [1, 1024]");
      }
      c.cells.push_back(static_cast<int>(v));
    }
    if (c.cells.size() != f.spec.inputs.size()) {
      throw Error("--coverage-cells gives " + std::to_string(c.cells.size()) + " counts for " +
                  std::to_string(f.spec.inputs.size()) + " inputs (one per input)");
    }
  }
  if (!f.circular.empty()) {
    if (c.cells.empty()) throw Error("--circular applies to --coverage-cells only");
    c.circular = split_list(f.circular);
    for (const std::string& n : c.circular) {
      if (std::find(f.spec.inputs.begin(), f.spec.inputs.end(), n) == f.spec.inputs.end()) {
        throw Error("--circular names '" + probe::quote_text(n) + "', which is not an input");
      }
    }
  }
  if (c.cells.empty() && a.count("--coverage-min-rows") > 0) throw Error("--coverage-min-rows applies to --coverage-cells only");
}

std::vector<std::string> tokens(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> t;
  std::string w;
  while (in >> w) t.push_back(w);
  return t;
}

std::string read_file(const fs::path& p, bool& ok) {
  std::ifstream in(p, std::ios::binary);
  ok = static_cast<bool>(in);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// 1-based line of the first difference.
int first_difference_line(const std::string& a, const std::string& b) {
  int line = 1;
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (a[i] != b[i]) return line;
    if (a[i] == '\n') ++line;
  }
  return line;
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  if (!out) throw Error("cannot write '" + p.string() + "'");
  out << text;
  if (!out) throw Error("write failed: '" + p.string() + "'");
}

struct ModelsArgs {
  std::string manifest, models_dir, repo = PROBE_TRAIN_REPO_DIR;
};

int verify_or_regenerate(const ModelsArgs& m, bool regenerate, bool quiet) {
  const fs::path repo(m.repo);
  const fs::path manifest = m.manifest.empty() ? repo / "anfis/models/manifest.txt" : fs::path(m.manifest);
  const fs::path models = m.models_dir.empty() ? repo / "anfis/generated" : fs::path(m.models_dir);
  const std::vector<FitSpec> specs = read_manifest(manifest.string());
  if (specs.empty()) throw Error("manifest '" + manifest.string() + "' lists no model");
  std::set<std::string> names;
  for (const FitSpec& s : specs) {
    if (!names.insert(s.name).second) throw Error("manifest '" + manifest.string() + "' lists model '" + s.name + "' twice");
  }
  if (regenerate) {
    std::error_code ec;
    fs::create_directories(models, ec);
    for (const FitSpec& s : specs) {
      const FitOutcome out = fit(s, repo.string());
      write_outputs(s, out, models.string());
      if (!quiet) {
        for (const std::string& file : output_files(s)) {
          std::fprintf(stderr, "probe-train: wrote %s/%s\n", models.string().c_str(), file.c_str());
        }
      }
    }
    return kExitOk;
  }
  // Fresh temporary folder, removed afterwards.
  std::error_code ec;
  fs::path tmp;
  for (int i = 0;; ++i) {
    tmp = fs::temp_directory_path() / ("probe-train-verify-" + std::to_string(::getpid()) + "-" + std::to_string(i));
    if (fs::create_directory(tmp, ec)) break;
    if (i > 1000) throw Error("cannot create a temporary folder under " + fs::temp_directory_path().string());
  }
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code e;
      fs::remove_all(p, e);
    }
  } cleanup{tmp};
  int differences = 0;
  std::set<std::string> produced;
  for (const FitSpec& s : specs) {
    const FitOutcome out = fit(s, repo.string());
    write_outputs(s, out, tmp.string());
    for (const std::string& file : output_files(s)) {
      produced.insert(file);
      bool ok_new = false, ok_old = false;
      const std::string fresh = read_file(tmp / file, ok_new);
      const std::string committed = read_file(models / file, ok_old);
      if (!ok_old) {
        fail_line("verify: " + (models / file).string() + " is missing (run probe-train --regenerate)");
        ++differences;
      } else if (!ok_new || fresh != committed) {
        fail_line("verify: " + (models / file).string() + " differs from a fresh run of its manifest line (first at line " +
                  std::to_string(first_difference_line(fresh, committed)) + ")");
        ++differences;
      } else if (!quiet) {
        std::fprintf(stderr, "probe-train: verify: %s identical\n", (models / file).string().c_str());
      }
    }
  }
  // Generated files nobody regenerates any more.
  if (fs::is_directory(models, ec)) {
    std::vector<std::string> stale;
    for (const auto& e : fs::directory_iterator(models, ec)) {
      const std::string ext = e.path().extension().string();
      if ((ext == ".hpp" || ext == ".fis") && produced.count(e.path().filename().string()) == 0) {
        stale.push_back(e.path().string());
      }
    }
    std::sort(stale.begin(), stale.end());
    for (const std::string& p : stale) {
      fail_line("verify: " + p + " is not produced by any line of " + manifest.string());
      ++differences;
    }
  }
  if (differences > 0) {
    fail_line("verify: " + std::to_string(differences) + " generated file(s) differ");
    return kExitFailure;
  }
  if (!quiet) std::fprintf(stderr, "probe-train: verify: %zu model(s) regenerate byte for byte\n", specs.size());
  return kExitOk;
}

}  // namespace

FitSpec parse_fit_line(const std::string& line) {
  std::vector<std::string> t = tokens(line);
  if (!t.empty() && t.front() == "probe-train") t.erase(t.begin());
  if (t.empty() || t.front() != "fit") throw Error("manifest line does not start with 'fit': " + probe::quote_text(line));
  t.erase(t.begin());
  CLI::App a{"fit"};
  FitArgs f;
  add_fit_options(a, f, false);
  std::vector<std::string> rev(t.rbegin(), t.rend());  // CLI11 takes the arguments reversed
  try {
    a.parse(rev);
  } catch (const CLI::ParseError& e) {
    throw Error("manifest line '" + probe::quote_text(line) + "': " + e.what());
  }
  finish(a, f);
  return f.spec;
}

std::vector<FitSpec> read_manifest(const std::string& path) {
  // Line by line (probe/line_source.hpp): a manifest line is a command line.
  probe::LineSource in(probe::LineLimits{4096, 0, false, "a training manifest"});
  std::string why;
  if (!in.open(path, why)) throw Error("cannot open manifest '" + path + "'");
  std::vector<FitSpec> specs;
  std::string line;
  int n = 0;
  while (in.read_line(line)) {
    ++n;
    const std::size_t b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    try {
      specs.push_back(parse_fit_line(line));
    } catch (const Error& e) {
      throw Error(path + ":" + std::to_string(n) + ": " + e.what());
    }
  }
  if (!in.error().empty()) throw Error(path + ":" + std::to_string(n + 1) + ": " + in.error());
  return specs;
}

void write_outputs(const FitSpec& spec, const FitOutcome& out, const std::string& dir) {
  const fs::path d(dir);
  std::error_code ec;
  if (!fs::is_directory(d, ec)) throw Error("output folder '" + dir + "' does not exist");
  write_text(d / (spec.name + ".hpp"), header_text(spec, out));
  write_text(d / (spec.name + ".fis"), fis_text(out.result.fis));
  if (spec.coverage.enabled()) write_text(d / (spec.name + "_coverage.hpp"), coverage_text(spec, out));
}

int run(int argc, char** argv) {
  CLI::App app{
      "probe-train: trains first-order Sugeno ANFIS models (generalized bell MFs, thesis §4.1.2) with Jang's hybrid "
      "learning and writes them as constant C++ tables (anfis::Table) and MATLAB .fis files.\n"
      "  probe-train fit ...          train one model (see probe-train fit --help)\n"
      "  probe-train --verify         regenerate every model of the manifest into a temporary folder and fail if any "
      "differs byte for byte from the committed one\n"
      "  probe-train --regenerate     rewrite the committed models from the manifest"};
  app.name("probe-train");
  bool verify = false, regenerate = false, quiet = false;
  ModelsArgs models;
  app.add_flag("--verify", verify, "check the committed models (DESIGN.md §6)");
  app.add_flag("--regenerate", regenerate, "rewrite the committed models from the manifest");
  app.add_option("--manifest", models.manifest, "manifest (default REPO/anfis/models/manifest.txt)");
  app.add_option("--models-dir", models.models_dir, "folder of the committed models (default REPO/anfis/generated)");
  app.add_option("--repo", models.repo, "repository root: manifest data paths are relative to it")->capture_default_str();
  app.add_flag("--quiet", quiet, "print only failures");
  CLI::App* fit_cmd = app.add_subcommand("fit", "train one model and write OUT_DIR/NAME.hpp and OUT_DIR/NAME.fis (and NAME_coverage.hpp with --coverage-cells)");
  FitArgs f;
  add_fit_options(*fit_cmd, f, true);
  app.require_subcommand(0, 1);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    std::printf("%s", (fit_cmd->parsed() ? fit_cmd->help() : app.help()).c_str());
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    fail_line(e.what());
    return kExitUsage;
  }
  try {
    if (verify && regenerate) {
      fail_line("give --verify or --regenerate, not both");
      return kExitUsage;
    }
    if (verify || regenerate) {
      if (fit_cmd->parsed()) {
        fail_line("--verify/--regenerate do not take the fit subcommand");
        return kExitUsage;
      }
      return verify_or_regenerate(models, regenerate, quiet);
    }
    if (!fit_cmd->parsed()) {
      fail_line("nothing to do: give fit ..., --verify or --regenerate (see --help)");
      return kExitUsage;
    }
    try {
      finish(*fit_cmd, f);
    } catch (const Error& e) {
      fail_line(e.what());
      return kExitUsage;
    }
    {
      std::error_code ec;
      if (!fs::is_directory(f.out_dir, ec)) throw Error("output folder '" + f.out_dir + "' does not exist");
    }
    const bool q = f.quiet || quiet;
    const std::string name = f.spec.name;
    const FitOutcome out = fit(f.spec, "", [&](const EpochLog& l) {
      if (!q) {
        std::fprintf(stderr, "probe-train: %s epoch %d train_rmse %.6g val_rmse %.6g step %.4g\n", name.c_str(), l.epoch,
                     l.train_rmse, l.validation_rmse, l.step);
      }
    });
    write_outputs(f.spec, out, f.out_dir);
    if (!q) {
      std::fprintf(stderr, "probe-train: %s: %d rules, best epoch %d (%s), training RMSE %.6g, validation RMSE %.6g -> %s/%s.hpp, .fis%s\n",
                   name.c_str(), out.result.fis.rules(), out.result.best_epoch, out.result.stop_reason.c_str(),
                   out.result.train_rmse, out.result.validation_rmse, f.out_dir.c_str(), name.c_str(),
                   f.spec.coverage.enabled() ? ", _coverage.hpp" : "");
    }
    return kExitOk;
  } catch (const Error& e) {
    fail_line(e.what());
    return kExitFailure;
  } catch (const std::exception& e) {
    fail_line(std::string("internal error: ") + e.what());
    return kExitFailure;
  }
}

}  // namespace probe_train
