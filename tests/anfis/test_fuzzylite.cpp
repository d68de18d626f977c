// Cross-check with a real fuzzy library: every exported .fis is loaded into
// fuzzylite (Debian libfuzzylite-dev, fl::FisImporter, double precision) and
// evaluated on thousands of inputs inside its range; fuzzylite's output must
// equal our float inference (anfis::Model on the generated table) within
// 1e-5 relative.
//
// fuzzylite's reading of our .fis: gbellmf [a b c] -> Bell(center c, width a,
// slope b); 'linear' [p1 .. pN r] -> Linear (coefficients then constant);
// AndMethod prod -> AlgebraicProduct; DefuzzMethod wtaver -> WeightedAverage,
// set to TakagiSugeno here (sum w_i f_i / sum w_i, eq 4.1.10-4.1.11).
#include <gtest/gtest.h>

#include <fl/Headers.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "anfis/sugeno.hpp"
#include "demo_err3.hpp"
#include "demo_sinc2d.hpp"
#include "slf_acc_azimuth.hpp"
#include "slf_gyro.hpp"
#include "slf_incl_acc.hpp"
#include "slf_incl_gyro.hpp"
#include "slf_mag.hpp"
#include "slf_rate_az_angle.hpp"
#include "slf_rate_az_gyro.hpp"
#include "slf_rate_inc_angle.hpp"
#include "slf_rate_inc_gyro.hpp"
#include "slkf_q_az.hpp"
#include "slkf_q_inc.hpp"
#include "slkf_r_az.hpp"
#include "slkf_r_inc.hpp"
#include "probe_train/export.hpp"
#include "probe_train/fis.hpp"

namespace pt = probe_train;
namespace fs = std::filesystem;

namespace {

// The difference is measured relative to max(|y|, S), S = sum_i wbar_i
// (sum_j |p_ij x_j| + |r_i|): the size of the terms eq 4.1.11 adds up. Where
// they cancel (y crosses zero) a float evaluation has an absolute error of
// ~1e-7 S whatever |y| is, so |y| alone is no yardstick there; away from
// zero crossings (|y| >= S/10) the plain relative difference is reported too.
struct Stats {
  double max_rel = 0.0;    // |ours - fuzzylite| / max(|y|, S)
  double max_plain = 0.0;  // |ours - fuzzylite| / |y|, where |y| >= S/10
  int points = 0, compared = 0;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::unique_ptr<fl::Engine> load(const std::string& fis_text) {
  // fuzzylite treats an activation degree below its machine epsilon (1e-6
  // by default) as zero and skips the rule; MATLAB's evalfis, our trainer and
  // our inference keep it. A rule far from a point can still matter when its
  // linear consequent is large (slf_rate_az_gyro rule 3: 2536 x1 + ...), so
  // compare like with like.
  fl::fuzzylite::setMachEps(1e-300);
  std::unique_ptr<fl::Engine> e(fl::FisImporter().fromString(fis_text));
  auto* wa = dynamic_cast<fl::WeightedAverage*>(e->getOutputVariable(0)->getDefuzzifier());
  EXPECT_NE(wa, nullptr) << "DefuzzMethod='wtaver' should give fuzzylite's WeightedAverage";
  if (wa) wa->setType(fl::WeightedAverage::TakagiSugeno);
  // The .fis output range is the training target's [min, max]; a linear
  // consequent may extrapolate past it, which fuzzylite would clip (its
  // FisImporter locks outputs in range) but MATLAB's evalfis and our
  // inference do not.
  e->getOutputVariable(0)->setLockValueInRange(false);
  std::string status;
  EXPECT_TRUE(e->isReady(&status)) << status;
  return e;
}

template <std::size_t N, std::size_t M, std::size_t R>
pt::Fis to_fis(const anfis::Table<N, M, R>& t) {
  pt::Fis f;
  for (std::size_t j = 0; j < N; ++j) {
    f.input_names.push_back("x" + std::to_string(j + 1));
    f.in_min.push_back(static_cast<double>(t.in_min[j]));
    f.in_max.push_back(static_cast<double>(t.in_max[j]));
  }
  for (const anfis::Bell& b : t.mf) f.mf.push_back({b.input, static_cast<double>(b.a), static_cast<double>(b.b), static_cast<double>(b.c)});
  f.consequent.resize(static_cast<Eigen::Index>(R), static_cast<Eigen::Index>(N + 1));
  for (std::size_t i = 0; i < R; ++i) {
    f.antecedent.emplace_back(t.antecedent[i].begin(), t.antecedent[i].end());
    for (std::size_t j = 0; j <= N; ++j) {
      f.consequent(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = static_cast<double>(t.consequent[i][j]);
    }
  }
  f.fallback = static_cast<double>(t.fallback);
  return f;
}

template <std::size_t N, std::size_t M, std::size_t R>
Stats compare(const anfis::Model<N, M, R>& model, const std::string& fis_text, int points, unsigned seed) {
  std::unique_ptr<fl::Engine> e = load(fis_text);
  EXPECT_EQ(e->numberOfInputVariables(), N);
  EXPECT_EQ(e->getRuleBlock(0)->numberOfRules(), R);
  EXPECT_EQ(e->getRuleBlock(0)->getConjunction()->className(), "AlgebraicProduct");
  const pt::Fis ref = to_fis(model.table());
  std::vector<double> wbar;
  std::mt19937 g(seed);
  Stats s;
  for (int k = 0; k < points; ++k) {
    std::array<float, N> x;
    for (std::size_t j = 0; j < N; ++j) {
      const float a = model.table().in_min[j], b = model.table().in_max[j];
      x[j] = a + (b - a) * std::uniform_real_distribution<float>(0.0f, 1.0f)(g);
      x[j] = std::min(std::max(x[j], a), b);
      e->getInputVariable(j)->setValue(static_cast<fl::scalar>(x[j]));
    }
    e->process();
    const double want = e->getOutputVariable(0)->getValue();
    const anfis::Output o = model.evaluate(x);
    ++s.points;
    EXPECT_TRUE(o.from_rules()) << "no rule fired inside the trained range";
    if (!o.from_rules() || !std::isfinite(want)) continue;
    ++s.compared;
    double xd[N];
    for (std::size_t j = 0; j < N; ++j) xd[j] = static_cast<double>(x[j]);
    pt::evaluate(ref, xd, &wbar);
    double terms = 0.0;
    for (std::size_t i = 0; i < R; ++i) {
      double t = std::fabs(ref.consequent(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(N)));
      for (std::size_t j = 0; j < N; ++j) t += std::fabs(ref.consequent(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) * xd[j]);
      terms += wbar[i] * t;
    }
    const double diff = std::fabs(static_cast<double>(o.y) - want);
    s.max_rel = std::max(s.max_rel, diff / std::max(std::fabs(want), terms));
    if (std::fabs(want) >= 0.1 * terms) s.max_plain = std::max(s.max_plain, diff / std::fabs(want));
  }
  return s;
}

// A runtime-built table of fixed size from a trainer model.
template <std::size_t N, std::size_t M, std::size_t R>
anfis::Table<N, M, R> to_table(const pt::Fis& f) {
  anfis::Table<N, M, R> t{};
  EXPECT_EQ(static_cast<std::size_t>(f.inputs()), N);
  EXPECT_EQ(static_cast<std::size_t>(f.mfs()), M);
  EXPECT_EQ(static_cast<std::size_t>(f.rules()), R);
  for (std::size_t j = 0; j < N; ++j) {
    t.in_min[j] = static_cast<float>(f.in_min[j]);
    t.in_max[j] = static_cast<float>(f.in_max[j]);
  }
  for (std::size_t k = 0; k < M; ++k) {
    t.mf[k] = {static_cast<std::uint8_t>(f.mf[k].input), static_cast<float>(f.mf[k].a), static_cast<float>(f.mf[k].b),
               static_cast<float>(f.mf[k].c)};
  }
  for (std::size_t i = 0; i < R; ++i) {
    for (std::size_t j = 0; j < N; ++j) t.antecedent[i][j] = static_cast<std::uint8_t>(f.antecedent[i][j]);
    for (std::size_t j = 0; j <= N; ++j) {
      t.consequent[i][j] = static_cast<float>(f.consequent(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)));
    }
  }
  t.fallback = static_cast<float>(f.fallback);
  return t;
}

constexpr double kRelTol = 1e-5;

TEST(AnfisFuzzylite, CommittedModelsAgree) {
  const fs::path dir = fs::path(PROBE_REPO_DIR) / "anfis/generated";
  const Stats a = compare(anfis::models::demo_sinc2d, slurp(dir / "demo_sinc2d.fis"), 5000, 1);
  const Stats b = compare(anfis::models::demo_err3, slurp(dir / "demo_err3.fis"), 5000, 2);
  EXPECT_EQ(a.compared, 5000);
  EXPECT_EQ(b.compared, 5000);
  for (const Stats* s : {&a, &b}) {
    EXPECT_LT(s->max_rel, kRelTol);
    EXPECT_LT(s->max_plain, kRelTol);
  }
  std::printf("[fuzzylite] demo_sinc2d: max difference %.3g (relative to max(|y|, terms)), %.3g (plain relative, |y| >= terms/10), %d inputs\n",
              a.max_rel, a.max_plain, a.compared);
  std::printf("[fuzzylite] demo_err3:   max difference %.3g (relative to max(|y|, terms)), %.3g (plain relative, |y| >= terms/10), %d inputs\n",
              b.max_rel, b.max_plain, b.compared);
}

// The probe's SLF / SL-KF models (anfis/models/manifest.txt): every one.
TEST(AnfisFuzzylite, CommittedSlfModelsAgree) {
  const fs::path dir = fs::path(PROBE_REPO_DIR) / "anfis/generated";
  unsigned seed = 10;
  auto check = [&](const auto& model, const char* name) {
    const Stats s = compare(model, slurp(dir / (std::string(name) + ".fis")), 3000, ++seed);
    EXPECT_EQ(s.compared, 3000) << name;
    EXPECT_LT(s.max_rel, kRelTol) << name;
    EXPECT_LT(s.max_plain, kRelTol) << name;
    std::printf("[fuzzylite] %-19s max difference %.3g (relative to max(|y|, terms)), %d inputs\n", name, s.max_rel,
                s.compared);
  };
  namespace m = anfis::models;
  check(m::slf_mag, "slf_mag");
  check(m::slf_gyro, "slf_gyro");
  check(m::slf_acc_azimuth, "slf_acc_azimuth");
  check(m::slf_incl_acc, "slf_incl_acc");
  check(m::slf_incl_gyro, "slf_incl_gyro");
  check(m::slf_rate_az_gyro, "slf_rate_az_gyro");
  check(m::slf_rate_az_angle, "slf_rate_az_angle");
  check(m::slf_rate_inc_gyro, "slf_rate_inc_gyro");
  check(m::slf_rate_inc_angle, "slf_rate_inc_angle");
  check(m::slkf_q_az, "slkf_q_az");
  check(m::slkf_r_az, "slkf_r_az");
  check(m::slkf_q_inc, "slkf_q_inc");
  check(m::slkf_r_inc, "slkf_r_inc");
}

TEST(AnfisFuzzylite, FreshlyTrainedModelsAgree) {
  pt::FitSpec spec;
  spec.data = "synthetic:sinc2d:seed=21:n=600";
  spec.inputs = {"x1", "x2"};
  spec.target = "y";
  spec.structure.method = pt::Method::kGrid;
  spec.structure.rules = 9;
  spec.train.epochs = 20;
  spec.name = "grid9";
  const pt::FitOutcome g = pt::fit(spec, "");
  const anfis::Model mg{to_table<2, 6, 9>(g.result.fis)};
  ASSERT_TRUE(mg.valid());
  const Stats sg = compare(mg, pt::fis_text(g.result.fis), 4000, 3);

  spec.data = "synthetic:errmodel3:seed=22:n=600";
  spec.inputs = {"x1", "x2", "x3"};
  spec.structure.method = pt::Method::kCluster;
  spec.structure.rules = 5;
  spec.name = "cluster5";
  const pt::FitOutcome c = pt::fit(spec, "");
  const anfis::Model mc{to_table<3, 15, 5>(c.result.fis)};
  ASSERT_TRUE(mc.valid());
  const Stats sc = compare(mc, pt::fis_text(c.result.fis), 4000, 4);

  // The known reference system (non-integer b, off-grid centres).
  const pt::Fis ref = pt::rounded_to_float(pt::reference_sugeno2x4_fis());
  const anfis::Model mr{to_table<2, 4, 4>(ref)};
  const Stats sr = compare(mr, pt::fis_text(ref), 4000, 5);

  for (const Stats* s : {&sg, &sc, &sr}) {
    EXPECT_EQ(s->compared, s->points);
    EXPECT_LT(s->max_rel, kRelTol);
    EXPECT_LT(s->max_plain, kRelTol);
  }
  std::printf("[fuzzylite] grid 3x3: %.3g / %.3g, cluster 5 rules: %.3g / %.3g, reference 2x4: %.3g / %.3g (max difference: relative to max(|y|, terms) / plain relative)\n",
              sg.max_rel, sg.max_plain, sc.max_rel, sc.max_plain, sr.max_rel, sr.max_plain);
}

}  // namespace
