// The committed training data (anfis/data/*.csv) are what today's chain
// exports: scripts/train-models.sh --export re-runs the training runs through
// probe-eval as it is built (with the committed tables compiled in) and every
// cell must match the committed one. A change to the chain that moves what
// the models learn from fails here until the models are retrained
// (scripts/train-models.sh); ctest anfis_verify then checks that the tables
// follow from the data.
//
// anfis_training_data_fresh: the first run of each list (case1 seed 101 and
// field65 seed 201, a few seconds), against the first rows of each committed
// file (the script appends the runs in its order). anfis_training_data_fresh_long
// (label "long", PROBE_LONG_TESTS=1): every run, against whole files.
//
// Tolerance: the export prints 4 significant digits (%.4g; the well-path
// files 6), so two exports of the same chain agree to the last printed digit;
// a cell matches when |fresh - committed| <= 1e-3 * max(|fresh|, |committed|),
// one unit in the 4th digit, which absorbs a rounding flip of the last digit
// (a compiler that contracts a multiply-add differently) and nothing a chain
// change moves.
//
// Two columns feed themselves: the tables trained on them steer them.
// - err2_g of acc_corr_*.csv (Err2 against the gravity direction, which the
//   corrected accelerations steer): scripts/train-models.sh repeats that
//   stage until its data stop moving, but a few cells keep moving round after
//   round (2 and 9 of 124 000 cells of acc_corr_x and _z beyond the
//   tolerance from one round to the next); up to 1 %
//   of the column's cells may lie beyond it (a stale export moves most).
// - innovation_deg of slkf_r_az.csv and slkf_r_inc.csv (the SL-KF's own
//   innovation, steered by the variances the slkf tables give): a table
//   fitted on it moves it again by 3-7 % of a cell (median), round after
//   round; there is no fixed point to commit, and it is not compared. The
//   other columns of those rows (the SLF's modelled error, the shock, the
//   teaching error) are.
// scripts/train-models.sh (matches) applies the same rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "test_common/run_tool.hpp"
#include "test_common/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;

constexpr double kRelTolerance = 1e-3;

enum class Column { kCompared, kLenient, kSkipped };
constexpr double kLenientShare = 0.01;  ///< of a lenient column's cells, at most beyond the tolerance

struct SelfFedColumn {
  const char* file_prefix;
  const char* column;
  Column kind;
};
constexpr SelfFedColumn kSelfFed[] = {{"acc_corr_", "err2_g", Column::kLenient},
                                      {"slkf_r_", "innovation_deg", Column::kSkipped}};

// How each of the header's columns is compared.
std::vector<Column> column_kinds(const std::string& file, const std::string& header) {
  std::vector<Column> kinds;
  std::stringstream ss(header);
  std::string name;
  while (std::getline(ss, name, ',')) {
    Column kind = Column::kCompared;
    for (const SelfFedColumn& c : kSelfFed) {
      if (file.rfind(c.file_prefix, 0) == 0 && name == c.column) kind = c.kind;
    }
    kinds.push_back(kind);
  }
  return kinds;
}

struct Csv {
  std::string header;
  std::vector<std::vector<double>> rows;
  bool ok = false;
};

Csv read_csv(const fs::path& p) {
  Csv c;
  std::ifstream in(p);
  if (!in || !std::getline(in, c.header)) return c;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    c.rows.push_back(std::move(row));
  }
  c.ok = true;
  return c;
}

bool cell_matches(double fresh, double committed) {
  return std::fabs(fresh - committed) <= kRelTolerance * std::fmax(std::fabs(fresh), std::fabs(committed));
}

struct Comparison {
  size_t cells = 0, differing = 0;
  size_t lenient_cells = 0, lenient_differing = 0;
  std::string first;  ///< the first differing cell, for the message
};

// Compares the fresh rows with the committed file's first rows (whole_file:
// and the row counts must be equal). A differing cell of a lenient column
// counts in lenient_differing only.
Comparison compare(const Csv& fresh, const Csv& committed, const std::vector<Column>& kinds, bool whole_file) {
  Comparison c;
  for (size_t i = 0; i < fresh.rows.size(); ++i) {
    const std::vector<double>& f = fresh.rows[i];
    const std::vector<double>* k = i < committed.rows.size() ? &committed.rows[i] : nullptr;
    for (size_t j = 0; j < f.size(); ++j) {
      const Column kind = j < kinds.size() ? kinds[j] : Column::kCompared;
      if (kind == Column::kSkipped) continue;
      const bool match = k != nullptr && j < k->size() && cell_matches(f[j], (*k)[j]);
      if (kind == Column::kLenient) {
        ++c.lenient_cells;
        if (!match) ++c.lenient_differing;
        continue;
      }
      ++c.cells;
      if (match) continue;
      ++c.differing;
      if (c.first.empty()) {
        std::ostringstream m;
        m << "data row " << i + 1 << " column " << j + 1 << ": fresh " << f[j] << ", committed ";
        if (k != nullptr && j < k->size()) {
          m << (*k)[j];
        } else {
          m << "none";
        }
        c.first = m.str();
      }
    }
  }
  if (whole_file && committed.rows.size() != fresh.rows.size()) {
    std::ostringstream m;
    m << "committed " << committed.rows.size() << " rows, fresh " << fresh.rows.size();
    if (c.first.empty()) c.first = m.str();
    ++c.differing;
  }
  return c;
}

// Exports the training runs (all, or the first `runs` of each list) and
// checks every committed file against its fresh rows.
void check_export(int runs) {
  const fs::path out = test_common::fresh_dir("export");
  std::vector<std::string> args{PROBE_REPO_DIR "/scripts/train-models.sh", "--export", out.string()};
  if (runs > 0) {
    args.push_back("--runs");
    args.push_back(std::to_string(runs));
  }
  args.push_back(PROBE_BUILD_DIR);
  const test_common::ToolResult r = test_common::run_tool("bash", args);
  ASSERT_EQ(r.code, 0) << r.err;

  const fs::path data = fs::path(PROBE_REPO_DIR) / "anfis" / "data";
  std::vector<fs::path> committed;
  for (const auto& e : fs::directory_iterator(data)) {
    if (e.path().extension() == ".csv") committed.push_back(e.path());
  }
  std::sort(committed.begin(), committed.end());
  ASSERT_FALSE(committed.empty()) << data;
  for (const fs::path& k : committed) {
    SCOPED_TRACE(k.filename().string());
    const Csv kc = read_csv(k);
    const Csv fc = read_csv(out / k.filename());
    ASSERT_TRUE(kc.ok) << k;
    ASSERT_TRUE(fc.ok) << "the export wrote no " << k.filename();
    EXPECT_EQ(fc.header, kc.header);
    // A run that exports nothing would compare nothing: every file gets rows
    // from the first runs (the SLF and SL-KF ones from case1, the well-path
    // ones from field65).
    EXPECT_GT(fc.rows.size(), 0u);
    EXPECT_LE(fc.rows.size(), kc.rows.size());
    const Comparison c = compare(fc, kc, column_kinds(k.filename().string(), kc.header), runs == 0);
    EXPECT_EQ(c.differing, 0u) << c.differing << " of " << c.cells << " cells differ from today's chain (first: " << c.first
                               << "); retrain with scripts/train-models.sh";
    EXPECT_LE(static_cast<double>(c.lenient_differing), kLenientShare * static_cast<double>(c.lenient_cells))
        << c.lenient_differing << " of " << c.lenient_cells << " cells of a self-fed column differ from today's chain";
  }
}

bool long_tests() {
  const char* on = std::getenv("PROBE_LONG_TESTS");
  return on != nullptr && std::string(on) == "1";
}

TEST(TrainingData, CellMatchIsOneUnitInTheFourthDigit) {
  EXPECT_TRUE(cell_matches(0.1234, 0.1234));
  EXPECT_TRUE(cell_matches(0.1234, 0.1235));
  EXPECT_FALSE(cell_matches(0.1234, 0.1237));
  EXPECT_FALSE(cell_matches(8.895e-07, 8.905e-07 + 1e-10));
  EXPECT_TRUE(cell_matches(0.0, 0.0));
  EXPECT_FALSE(cell_matches(0.0, 1e-30));
  EXPECT_FALSE(cell_matches(-0.5, 0.5));
}

TEST(TrainingData, OnlyTheSelfFedColumnsAreLenient) {
  using K = Column;
  EXPECT_EQ(column_kinds("slkf_r_az.csv", "innovation_deg,fused_angle_error_deg,shock_g,err_deg"),
            (std::vector<K>{K::kSkipped, K::kCompared, K::kCompared, K::kCompared}));
  EXPECT_EQ(column_kinds("slkf_q_az.csv", "rate_disagreement_dps,fused_rate_error_dps,shock_g,err_dps"),
            (std::vector<K>{K::kCompared, K::kCompared, K::kCompared, K::kCompared}));
  EXPECT_EQ(column_kinds("acc_corr_z.csv", "err1_g,err2_g,perp_rate_dps,resid_g"),
            (std::vector<K>{K::kCompared, K::kLenient, K::kCompared, K::kCompared}));
  EXPECT_EQ(column_kinds("slf_mag.csv", "innovation_deg,err2_g"), (std::vector<K>{K::kCompared, K::kCompared}));
}

TEST(TrainingData, ALenientColumnStillCountsItsDifferences) {
  Csv fresh, committed;
  fresh.rows = {{1.0, 2.0}, {1.0, 2.0}};
  committed.rows = {{1.0, 2.0}, {1.0, 2.5}};
  const Comparison c = compare(fresh, committed, {Column::kCompared, Column::kLenient}, true);
  EXPECT_EQ(c.differing, 0u);
  EXPECT_EQ(c.lenient_cells, 2u);
  EXPECT_EQ(c.lenient_differing, 1u);
  const Comparison strict = compare(fresh, committed, {Column::kCompared, Column::kCompared}, true);
  EXPECT_EQ(strict.differing, 1u);
  EXPECT_EQ(strict.first, "data row 2 column 2: fresh 2, committed 2.5");
}

TEST(TrainingData, FirstRunsMatchTodaysChain) { check_export(1); }

TEST(TrainingData, EveryRunMatchesTodaysChain) {
  if (!long_tests()) GTEST_SKIP() << "set PROBE_LONG_TESTS=1 to re-export every training run";
  check_export(0);
}

}  // namespace
