// tools/probe-train: least squares, hybrid learning on a known Sugeno system,
// subtractive clustering, the deterministic split, reproducible exports and
// the data it refuses.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "probe_train/dataset.hpp"
#include "probe_train/detmath.hpp"
#include "probe_train/export.hpp"
#include "probe_train/fis.hpp"
#include "probe_train/train.hpp"
#include "test_common/temp_dir.hpp"

namespace pt = probe_train;
namespace fs = std::filesystem;

namespace {

pt::Dataset sample_reference(int n, std::uint64_t seed) {
  return pt::synthetic("synthetic:sugeno2x4:seed=" + std::to_string(seed) + ":n=" + std::to_string(n), {"x1", "x2"}, "y");
}

TEST(ProbeTrainMath, DeterministicFunctionsMatchLibm) {
  double worst = 0.0;
  for (int i = -2000; i <= 2000; ++i) {
    const double x = i * 0.0173;
    worst = std::max(worst, std::fabs(pt::det::exp(x) - std::exp(x)) / std::exp(x));
    worst = std::max(worst, std::fabs(pt::det::sin(x) - std::sin(x)));
    worst = std::max(worst, std::fabs(pt::det::cos(x) - std::cos(x)));
    worst = std::max(worst, std::fabs(pt::det::tanh(x) - std::tanh(x)));
    const double y = std::exp(x * 0.3);
    worst = std::max(worst, std::fabs(pt::det::log(y) - std::log(y)) / std::max(1.0, std::fabs(std::log(y))));
  }
  EXPECT_LT(worst, 4e-15);
  EXPECT_EQ(pt::det::exp(-800.0), 0.0);
  EXPECT_EQ(pt::det::pow(0.0, 2.0), 0.0);
}

TEST(ProbeTrainSplit, FiveToOneDisjointAndSeeded) {
  const pt::Split s = pt::split_5to1(600, 7);
  EXPECT_EQ(s.train.size(), 500u);
  EXPECT_EQ(s.validation.size(), 100u);
  std::set<Eigen::Index> all(s.train.begin(), s.train.end());
  all.insert(s.validation.begin(), s.validation.end());
  EXPECT_EQ(all.size(), 600u);
  const pt::Split again = pt::split_5to1(600, 7), other = pt::split_5to1(600, 8);
  EXPECT_EQ(s.validation, again.validation);
  EXPECT_NE(s.validation, other.validation);
  EXPECT_EQ(pt::split_5to1(7, 1).validation.size(), 1u);  // round(7/6)
}

TEST(ProbeTrainSplit, ShuffleIsPinned) {
  // std::mt19937_64's sequence is fixed by the standard and the shuffle is
  // ours, so this permutation is the same on every platform (--verify relies
  // on it). If this changes, every committed model changes.
  const std::vector<Eigen::Index> p = pt::shuffled_indices(10, 1);
  const std::vector<Eigen::Index> want = {1, 7, 3, 9, 4, 0, 5, 2, 6, 8};
  EXPECT_EQ(p, want);
  pt::Rng r(42);
  for (int i = 0; i < 1000; ++i) {
    EXPECT_LT(r.below(3), 3u);
    const double u = r.uniform();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
}

TEST(ProbeTrainLse, RecoversConsequentsForAFixedPremise) {
  // Data from the known system; the premise copied, consequents zeroed:
  // least squares alone must give back the true p, q, r (eq 4.1.8-4.1.9).
  const pt::Fis truth = pt::reference_sugeno2x4_fis();
  const pt::Dataset d = sample_reference(400, 3);
  pt::Fis f = truth;
  f.consequent.setZero();
  pt::solve_consequents(f, d.x, d.y, 1e-14);
  EXPECT_LT((f.consequent - truth.consequent).cwiseAbs().maxCoeff(), 1e-6) << f.consequent;
}

TEST(ProbeTrainHybrid, RecoversAKnownSugenoSystem) {
  // The 2-input, 4-rule system is learnt from a grid start (centres at the
  // range ends, a = 0.5, b = 2: not the true premise) and must match it on
  // held-out points drawn with another seed.
  pt::FitSpec spec;
  spec.data = "synthetic:sugeno2x4:seed=11:n=1200";
  spec.inputs = {"x1", "x2"};
  spec.target = "y";
  spec.structure.method = pt::Method::kGrid;
  spec.structure.rules = 4;
  spec.train.epochs = 300;
  spec.train.patience = 300;
  spec.name = "recover";
  const pt::FitOutcome out = pt::fit(spec, "");
  const pt::Dataset held = sample_reference(2000, 99);
  double sd = 0.0;
  const double mean = held.y.mean();
  for (Eigen::Index i = 0; i < held.rows(); ++i) sd += (held.y(i) - mean) * (held.y(i) - mean);
  sd = std::sqrt(sd / static_cast<double>(held.rows()));
  const double e = pt::rmse(out.result.fis, held.x, held.y);
  EXPECT_LT(e, 0.01 * sd) << "held-out RMSE " << e << ", target sd " << sd;
  EXPECT_LT(out.result.validation_rmse, 0.01 * sd);
  // The gradient steps on the premise did the work: the training error fell
  // by more than 5x from epoch 1 (least squares on the initial grid).
  EXPECT_LT(out.result.log.back().train_rmse, 0.2 * out.result.log.front().train_rmse);
}

TEST(ProbeTrainHybrid, FixedSlopeKeepsBAndStillLearns) {
  // --fixed-slope 2: every b stays exactly 2 (the probe's fast layer 1)
  // while a and c are trained; the known system is still recovered well, and
  // the header says so in its command line and cost line.
  pt::FitSpec spec;
  spec.data = "synthetic:sugeno2x4:seed=11:n=1200";
  spec.inputs = {"x1", "x2"};
  spec.target = "y";
  spec.structure.method = pt::Method::kGrid;
  spec.structure.rules = 4;
  spec.train.epochs = 300;
  spec.train.patience = 300;
  spec.train.fixed_slope = 2.0;
  spec.name = "recover_b2";
  const pt::FitOutcome out = pt::fit(spec, "");
  for (const pt::BellD& b : out.result.fis.mf) EXPECT_EQ(b.b, 2.0);
  const pt::Dataset held = sample_reference(2000, 99);
  double sd = 0.0;
  const double mean = held.y.mean();
  for (Eigen::Index i = 0; i < held.rows(); ++i) sd += (held.y(i) - mean) * (held.y(i) - mean);
  sd = std::sqrt(sd / static_cast<double>(held.rows()));
  EXPECT_LT(pt::rmse(out.result.fis, held.x, held.y), 0.05 * sd);
  EXPECT_LT(out.result.log.back().train_rmse, 0.5 * out.result.log.front().train_rmse) << "a and c must still move";
  const std::string h = pt::header_text(spec, out);
  EXPECT_NE(h.find("--fixed-slope 2"), std::string::npos);
  EXPECT_NE(h.find("with b = 2"), std::string::npos);
}

TEST(ProbeTrainHybrid, ExactForAPlane) {
  // A plane is one linear consequent: any rule base fits it exactly.
  pt::FitSpec spec;
  spec.data = "synthetic:plane2d:seed=2:n=300";
  spec.inputs = {"x1", "x2"};
  spec.target = "y";
  spec.structure.rules = 3;
  spec.train.epochs = 5;
  spec.name = "plane";
  const pt::FitOutcome out = pt::fit(spec, "");
  EXPECT_LT(out.result.validation_rmse, 1e-5);
}

TEST(ProbeTrainHybrid, BestValidationEpochIsKept) {
  pt::FitSpec spec;
  spec.data = "synthetic:sinc2d:seed=4:n=600";
  spec.inputs = {"x1", "x2"};
  spec.target = "y";
  spec.structure.method = pt::Method::kGrid;
  spec.structure.rules = 9;
  spec.train.epochs = 40;
  spec.train.patience = 5;
  spec.name = "sinc";
  const pt::FitOutcome out = pt::fit(spec, "");
  double best = 1e300;
  int best_epoch = 0;
  for (const pt::EpochLog& l : out.result.log) {
    if (l.validation_rmse < best) best = l.validation_rmse, best_epoch = l.epoch;
  }
  EXPECT_EQ(out.result.best_epoch, best_epoch);
  EXPECT_LE(static_cast<int>(out.result.log.size()), 40);
  if (out.result.epochs_run < 40) {
    EXPECT_EQ(out.result.epochs_run - out.result.best_epoch, 5);
  }
}

TEST(ProbeTrainCluster, FindsFourWellSeparatedBlobs) {
  const pt::Dataset d = pt::synthetic("synthetic:blobs4:seed=5:n=400", {"x1", "x2"}, "y");
  Eigen::MatrixXd pts(d.rows(), 2);
  pts = d.x;  // already inside [0,1]
  const Eigen::MatrixXd c = pt::subtractive_clustering(pts, pt::ClusterOptions{});
  ASSERT_EQ(c.rows(), 4) << c;
  // Each blob centre has a cluster centre within 0.05.
  const double cx[4] = {0.2, 0.8, 0.2, 0.8}, cy[4] = {0.2, 0.2, 0.8, 0.8};
  for (int k = 0; k < 4; ++k) {
    double best = 1e9;
    for (Eigen::Index i = 0; i < c.rows(); ++i) best = std::min(best, std::hypot(c(i, 0) - cx[k], c(i, 1) - cy[k]));
    EXPECT_LT(best, 0.05) << "blob " << k;
  }
  // Through the trainer's structure step with the target as a third axis.
  pt::StructureOptions so;
  so.method = pt::Method::kCluster;
  so.fixed_radius = true;
  so.rules = 0;
  pt::StructureInfo info;
  const pt::Fis f = pt::initial_structure(d, pt::make_normaliser(d), so, &info);
  EXPECT_EQ(f.rules(), 4) << info.description;
}

TEST(ProbeTrainCluster, RadiusSearchGivesTheRequestedRules) {
  const pt::Dataset d = pt::synthetic("synthetic:errmodel3:seed=1:n=500", {"x1", "x2", "x3"}, "y");
  for (int r : {2, 5, 7}) {
    pt::StructureOptions so;
    so.rules = r;
    pt::StructureInfo info;
    const pt::Fis f = pt::initial_structure(d, pt::make_normaliser(d), so, &info);
    EXPECT_EQ(f.rules(), r) << info.description;
    EXPECT_EQ(f.mfs(), 3 * r);
  }
}

TEST(ProbeTrainExport, SameSeedSameBytes) {
  pt::FitSpec spec;
  spec.data = "synthetic:errmodel3:seed=2:n=400";
  spec.inputs = {"x1", "x2", "x3"};
  spec.target = "y";
  spec.structure.rules = 4;
  spec.train.epochs = 15;
  spec.name = "det";
  const pt::FitOutcome a = pt::fit(spec, ""), b = pt::fit(spec, "");
  EXPECT_EQ(pt::header_text(spec, a), pt::header_text(spec, b));
  EXPECT_EQ(pt::fis_text(a.result.fis), pt::fis_text(b.result.fis));
  spec.seed = 2;
  const pt::FitOutcome c = pt::fit(spec, "");
  EXPECT_NE(pt::fis_text(a.result.fis), pt::fis_text(c.result.fis));
  const std::string h = pt::header_text(spec, c);
  EXPECT_EQ(h.rfind("// Generated by probe-train \u2014 do not edit.\n", 0), 0u);
  EXPECT_NE(h.find("// Command: probe-train fit --data synthetic:errmodel3:seed=2:n=400"), std::string::npos);
  EXPECT_NE(h.find("validation RMSE"), std::string::npos);
}

TEST(ProbeTrainExport, FloatLiterals) {
  EXPECT_EQ(pt::float_literal(2.0), "2.0f");
  EXPECT_EQ(pt::float_literal(0.1), "0.100000001f");
  EXPECT_EQ(pt::float_literal(-1e-20), "-9.99999968e-21f");
  EXPECT_EQ(pt::float_literal(1e30), "1.00000002e+30f");
  // %.9g round-trips every float.
  for (float v : {0.1f, 1.0f / 3.0f, 3.14159274f, -7.5e-12f, 6.02e23f}) {
    std::string s = pt::float_literal(v);
    s.pop_back();
    EXPECT_EQ(std::stof(s), v);
  }
}

// --- data the trainer refuses ------------------------------------------------

std::string write_tmp(const std::string& name, const std::string& text) {
  const fs::path p = test_common::test_dir() / name;
  std::ofstream(p) << text;
  return p.string();
}

std::string fit_error(const std::string& csv, const std::vector<std::string>& inputs = {"a", "b"}, int rules = 2) {
  pt::FitSpec spec;
  spec.data = csv;
  spec.inputs = inputs;
  spec.target = "y";
  spec.structure.rules = rules;
  spec.train.epochs = 3;
  spec.name = "bad";
  try {
    pt::fit(spec, "");
  } catch (const pt::Error& e) {
    return e.what();
  }
  return "";
}

std::string rows(int n, bool constant_b = false) {
  std::string s = "a,b,y\n";
  for (int i = 0; i < n; ++i) {
    s += std::to_string(i * 0.1) + "," + (constant_b ? "3.5" : std::to_string((i * 7) % 11)) + "," + std::to_string(i) + "\n";
  }
  return s;
}

TEST(ProbeTrainData, RefusesWhatItCannotUse) {
  EXPECT_NE(fit_error(write_tmp("few.csv", rows(8))).find("too few rows"), std::string::npos);
  EXPECT_NE(fit_error(write_tmp("const.csv", rows(100, true))).find("input column 'b'"), std::string::npos);
  EXPECT_NE(fit_error(write_tmp("const.csv", rows(100, true))).find("constant"), std::string::npos);
  std::string nan = rows(100);
  nan += "1,nan,3\n";
  EXPECT_NE(fit_error(write_tmp("nan.csv", nan)).find("not finite"), std::string::npos);
  std::string word = rows(100);
  word += "1,abc,3\n";
  EXPECT_NE(fit_error(write_tmp("word.csv", word)).find("'abc' is not a number"), std::string::npos);
  std::string ragged = rows(100);
  ragged += "1,2\n";
  const std::string e = fit_error(write_tmp("ragged.csv", ragged));
  EXPECT_NE(e.find("line 102: 2 fields, the header has 3"), std::string::npos) << e;
  EXPECT_NE(fit_error(write_tmp("ok.csv", rows(100)), {"a", "c"}).find("no column 'c'"), std::string::npos);
  EXPECT_NE(fit_error("/nonexistent/x.csv").find("cannot open"), std::string::npos);
  EXPECT_NE(fit_error(write_tmp("ok.csv", rows(100)), {"a", "a"}).find("named twice"), std::string::npos);
  EXPECT_NE(fit_error(write_tmp("ok.csv", rows(100)), {"a", "y"}).find("both an input and the target"), std::string::npos);
  EXPECT_NE(fit_error("synthetic:nope").find("unknown synthetic generator"), std::string::npos);
  EXPECT_NE(fit_error("synthetic:sinc2d:q=1").find("unknown key"), std::string::npos);
  // Unselected columns may be empty (as md_m in the sample CSV).
  EXPECT_EQ(fit_error(write_tmp("extra.csv", "a,b,skip,y\n" + [] {
                        std::string s;
                        for (int i = 0; i < 60; ++i) s += std::to_string(i) + "," + std::to_string((i * 7) % 13) + ",," + std::to_string(i % 5) + "\n";
                        return s;
                      }())),
            "");
}

}  // namespace
