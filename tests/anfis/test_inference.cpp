// anfis/ inference: hand-computed two-rule models (thesis eq 4.1.8-4.1.11),
// clamping and fallback flags, and no NaN/Inf from any input.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

#include "anfis/membership.hpp"
#include "anfis/sugeno.hpp"

namespace {

// Model A: two inputs, two rules, b = 1 so mu = 1/(1 + u^2).
//   rule 1: x1 is A1 (a=1, c=0) and x2 is B1 (a=2, c=0) -> f1 = x1 + x2
//   rule 2: x1 is A2 (a=1, c=1) and x2 is B2 (a=2, c=2) -> f2 = 2 x1 - x2 + 5
// trained range x1 in [-2, 3], x2 in [-4, 6]; fallback 0.5.
constexpr anfis::Table<2, 4, 2> kTableA{
    .in_min = {{-2.0f, -4.0f}},
    .in_max = {{3.0f, 6.0f}},
    .mf = {{{0, 1.0f, 1.0f, 0.0f}, {0, 1.0f, 1.0f, 1.0f}, {1, 2.0f, 1.0f, 0.0f}, {1, 2.0f, 1.0f, 2.0f}}},
    .antecedent = {{{{0, 2}}, {{1, 3}}}},
    .consequent = {{{{1.0f, 1.0f, 0.0f}}, {{2.0f, -1.0f, 5.0f}}}},
    .fallback = 0.5f,
};
constexpr anfis::Model kModelA{kTableA};
static_assert(kModelA.valid());
static_assert(anfis::valid(kTableA));

// Model B: one input, two rules with b = 1.5 and b = 2 (|u|^(2b) = |u|^3, u^4).
//   rule 1: x is A1 (a=2, b=1.5, c=0) -> f1 = 0.5 x + 1
//   rule 2: x is A2 (a=1, b=2,   c=4) -> f2 = -x + 10
constexpr anfis::Table<1, 2, 2> kTableB{
    .in_min = {{-10.0f}},
    .in_max = {{10.0f}},
    .mf = {{{0, 2.0f, 1.5f, 0.0f}, {0, 1.0f, 2.0f, 4.0f}}},
    .antecedent = {{{{0}}, {{1}}}},
    .consequent = {{{{0.5f, 1.0f}}, {{-1.0f, 10.0f}}}},
    .fallback = 3.0f,
};
constexpr anfis::Model kModelB{kTableB};
static_assert(kModelB.valid());

constexpr double kTol = 2e-6;  // relative; float evaluation of a few dozen operations

void expect_rel(float got, double want, double tol = kTol) {
  EXPECT_NEAR(static_cast<double>(got), want, tol * std::max(1.0, std::fabs(want))) << "want " << want;
}

// A clustered model's grid, as probe-train writes it (one call): rule i takes
// MF i of every input, and a wrong index would send a rule to another
// input's MF.
TEST(AnfisInference, OneMfPerRuleIsTheClusteredGrid) {
  static_assert(anfis::one_mf_per_rule<2, 2>() == kTableA.antecedent);
  static_assert(anfis::one_mf_per_rule<1, 2>() == kTableB.antecedent);
  constexpr auto grid = anfis::one_mf_per_rule<4, 5>();
  for (std::size_t i = 0; i < 5; ++i) {
    for (std::size_t j = 0; j < 4; ++j) EXPECT_EQ(grid[i][j], j * 5 + i) << "rule " << i << " input " << j;
  }
  EXPECT_EQ(grid[4], (std::array<std::uint8_t, 4>{{4, 9, 14, 19}}));
}

TEST(AnfisInference, TwoRulesAtBothCentres) {
  // x = (1, 2): rule 1: u1 = 1 -> mu = 1/2, u2 = 2/2 = 1 -> 1/2, w1 = 1/4.
  // rule 2: u1 = 0, u2 = 0 -> w2 = 1. wbar = (0.25, 1)/1.25 = (0.2, 0.8).
  // f1 = 1 + 2 = 3, f2 = 2 - 2 + 5 = 5 -> y = 0.2*3 + 0.8*5 = 4.6.
  std::array<float, 2> wbar{};
  const anfis::Output o = kModelA.evaluate({1.0f, 2.0f}, wbar);
  EXPECT_EQ(o.flags, 0);
  EXPECT_TRUE(o.from_rules());
  expect_rel(o.y, 4.6);
  expect_rel(wbar[0], 0.2);
  expect_rel(wbar[1], 0.8);
}

TEST(AnfisInference, TwoRulesAtOrigin) {
  // x = (0, 0): rule 1 at its centre, w1 = 1; rule 2: u1 = -1, u2 = -1
  // -> w2 = 1/4; wbar = (0.8, 0.2); f1 = 0, f2 = 5 -> y = 1.
  const anfis::Output o = kModelA.evaluate({0.0f, 0.0f});
  EXPECT_EQ(o.flags, 0);
  expect_rel(o.y, 1.0);
}

TEST(AnfisInference, TwoRulesAtACorner) {
  // x = (3, -4): rule 1: u = 3 -> 1/10, u = -2 -> 1/5, w1 = 1/50;
  // rule 2: u = 2 -> 1/5, u = -3 -> 1/10, w2 = 1/50: wbar = (1/2, 1/2).
  // f1 = -1, f2 = 6 + 4 + 5 = 15 -> y = 7.
  const anfis::Output o = kModelA.evaluate({3.0f, -4.0f});
  EXPECT_EQ(o.flags, 0);
  expect_rel(o.y, 7.0);
}

TEST(AnfisInference, NonIntegerSlope) {
  // x = 8: rule 1 u = 4, |u|^(2*1.5) = 64 -> mu = 1/65; rule 2 u = 4,
  // u^4 = 256 -> 1/257. wbar1 = 257/322, wbar2 = 65/322; f1 = 5, f2 = 2
  // -> y = (257*5 + 65*2)/322 = 1415/322.
  std::array<float, 2> wbar{};
  anfis::Output o = kModelB.evaluate({8.0f}, wbar);
  EXPECT_EQ(o.flags, 0);
  expect_rel(o.y, 1415.0 / 322.0);
  expect_rel(wbar[0], 257.0 / 322.0);
  // x = 2: u = 1 -> 1/2; u = -2 -> 16 -> 1/17. wbar = (17/19, 2/19);
  // f1 = 2, f2 = 8 -> y = (34 + 16)/19 = 50/19.
  o = kModelB.evaluate({2.0f}, wbar);
  expect_rel(o.y, 50.0 / 19.0);
  expect_rel(wbar[1], 2.0 / 19.0);
}

// Model C: the b = 2 fast path (Model::slope2(), probe-train --fixed-slope 2).
// Two inputs, two rules, every b = 2 so mu = 1/(1 + u^4).
//   rule 1: x1 is A1 (a=1, c=0) and x2 is B1 (a=2, c=0) -> f1 = x1 + x2
//   rule 2: x1 is A2 (a=1, c=1) and x2 is B2 (a=2, c=2) -> f2 = 2 x1 - x2 + 5
constexpr anfis::Table<2, 4, 2> kTableC{
    .in_min = {{-2.0f, -4.0f}},
    .in_max = {{3.0f, 6.0f}},
    .mf = {{{0, 1.0f, 2.0f, 0.0f}, {0, 1.0f, 2.0f, 1.0f}, {1, 2.0f, 2.0f, 0.0f}, {1, 2.0f, 2.0f, 2.0f}}},
    .antecedent = {{{{0, 2}}, {{1, 3}}}},
    .consequent = {{{{1.0f, 1.0f, 0.0f}}, {{2.0f, -1.0f, 5.0f}}}},
    .fallback = 0.5f,
};
constexpr anfis::Model kModelC{kTableC};
static_assert(kModelC.valid());
static_assert(kModelC.slope2(), "every b == 2: the fast layer 1");
static_assert(!kModelA.slope2() && !kModelB.slope2(), "b = 1, b = 1.5: the general layer 1");

TEST(AnfisInference, SlopeTwoFastPathByHand) {
  // x = (2, -2): rule 1: u = 2 -> 1/17, u = -1 -> 1/2, w1 = 1/34;
  // rule 2: u = 1 -> 1/2, u = -2 -> 1/17, w2 = 1/34: wbar = (1/2, 1/2).
  // f1 = 0, f2 = 4 + 2 + 5 = 11 -> y = 5.5.
  std::array<float, 2> wbar{};
  anfis::Output o = kModelC.evaluate({2.0f, -2.0f}, wbar);
  EXPECT_EQ(o.flags, 0);
  expect_rel(o.y, 5.5);
  expect_rel(wbar[0], 0.5);
  // x = (0, 1): rule 1: 1 * 1/(1 + 1/16) = 16/17; rule 2: u = -1 -> 1/2,
  // u = -1/2 -> 16/17: w2 = 8/17. wbar = (2/3, 1/3); f1 = 1, f2 = 4 -> y = 2.
  o = kModelC.evaluate({0.0f, 1.0f}, wbar);
  expect_rel(o.y, 2.0);
  expect_rel(wbar[1], 1.0 / 3.0);
}

TEST(AnfisInference, SlopeTwoFastPathEqualsTheGeneralBell) {
  // The fast layer 1 must be the same function as bell_of_square with b = 2
  // (which the fuzzylite cross-check covers): compare on random inputs,
  // including far outside the MFs (u^4 overflowing to Inf must give mu = 0,
  // never NaN).
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<float> xin(-2.0f, 3.0f), yin(-4.0f, 6.0f);
  for (int k = 0; k < 20000; ++k) {
    const float x1 = xin(rng), x2 = yin(rng);
    std::array<float, 2> wbar{};
    const anfis::Output o = kModelC.evaluate({x1, x2}, wbar);
    // The general formula, evaluated in double from the same table.
    double w[2], f[2];
    for (int i = 0; i < 2; ++i) {
      const auto& m1 = kTableC.mf[kTableC.antecedent[i][0]];
      const auto& m2 = kTableC.mf[kTableC.antecedent[i][1]];
      const double u1 = (x1 - m1.c) / m1.a, u2 = (x2 - m2.c) / m2.a;
      const double b1 = static_cast<double>(anfis::bell_of_square(static_cast<float>(u1 * u1), 2.0f));
      const double b2 = static_cast<double>(anfis::bell_of_square(static_cast<float>(u2 * u2), 2.0f));
      w[i] = b1 * b2;
      const auto& p = kTableC.consequent[i];
      f[i] = p[0] * x1 + p[1] * x2 + p[2];
    }
    const double want = (w[0] * f[0] + w[1] * f[1]) / (w[0] + w[1]);
    ASSERT_NEAR(o.y, want, 1e-5 * std::max(1.0, std::fabs(want))) << x1 << ", " << x2;
    ASSERT_NEAR(wbar[0], w[0] / (w[0] + w[1]), 1e-5);
  }
  // A table whose MF is so narrow that u^4 overflows: mu = 0 there, the
  // other rule carries the output, and nothing is NaN.
  anfis::Table<2, 4, 2> narrow = kTableC;
  narrow.mf[1].a = 1.0e-12f;
  const anfis::Model model{narrow};
  ASSERT_TRUE(model.slope2());
  std::array<float, 2> wbar{};
  const anfis::Output o = model.evaluate({3.0f, 0.0f}, wbar);
  EXPECT_TRUE(std::isfinite(o.y));
  EXPECT_EQ(wbar[1], 0.0f);
  expect_rel(o.y, 3.0);  // rule 1 alone: f1 = 3 + 0
}

TEST(AnfisInference, ClampsOutsideTheTrainedRange) {
  // x = (10, 2) is clamped to (3, 2): rule 1: u = 3 -> 1/10, u = 1 -> 1/2,
  // w1 = 1/20; rule 2: u = 2 -> 1/5, u = 0 -> 1, w2 = 1/5; wbar = (0.2, 0.8);
  // f1 = 5, f2 = 6 - 2 + 5 = 9 -> y = 1 + 7.2 = 8.2.
  const anfis::Output o = kModelA.evaluate({10.0f, 2.0f});
  EXPECT_EQ(o.flags, anfis::kClamped);
  EXPECT_TRUE(o.from_rules());
  expect_rel(o.y, 8.2);
  // Below the range: same as at the limit.
  const anfis::Output lo = kModelA.evaluate({-1e30f, -4.0f});
  EXPECT_EQ(lo.flags, anfis::kClamped);
  EXPECT_FLOAT_EQ(lo.y, kModelA.evaluate({-2.0f, -4.0f}).y);
}

TEST(AnfisInference, RejectsNonFiniteInputs) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (const std::array<float, 2>& x : {std::array<float, 2>{nan, 0.0f}, std::array<float, 2>{0.0f, inf},
                                        std::array<float, 2>{-inf, nan}}) {
    std::array<float, 2> wbar{1.0f, 1.0f};
    const anfis::Output o = kModelA.evaluate(x, wbar);
    EXPECT_EQ(o.flags, anfis::kRejected);
    EXPECT_FALSE(o.from_rules());
    EXPECT_EQ(o.y, 0.5f);  // the table's fallback
    EXPECT_EQ(wbar[0], 0.0f);
    EXPECT_EQ(wbar[1], 0.0f);
  }
}

// One narrow rule: mu = 0 far from its centre (b log2 v > 100).
constexpr anfis::Table<1, 1, 1> kNarrow{
    .in_min = {{-1.0f}},
    .in_max = {{1.0f}},
    .mf = {{{0, 0.001f, 16.0f, 0.0f}}},
    .antecedent = {{{{0}}}},
    .consequent = {{{{2.0f, 1.0f}}}},
    .fallback = -7.0f,
};

TEST(AnfisInference, NoFiringFallsBack) {
  constexpr anfis::Model m{kNarrow};
  static_assert(m.valid());
  const anfis::Output far = m.evaluate({1.0f});
  EXPECT_EQ(far.flags, anfis::kNoFiring);
  EXPECT_EQ(far.y, -7.0f);
  const anfis::Output at = m.evaluate({0.0f});
  EXPECT_EQ(at.flags, 0);
  EXPECT_FLOAT_EQ(at.y, 1.0f);  // f = 2*0 + 1
}

// Four inputs whose product underflows: each mu ~ 1e-10 at x = 1e5 (b = 1),
// w ~ 1e-40 < kMinFiring (a float denormal): fallback, not 0/0.
constexpr anfis::Table<4, 4, 1> kUnderflow{
    .in_min = {{-1e5f, -1e5f, -1e5f, -1e5f}},
    .in_max = {{1e5f, 1e5f, 1e5f, 1e5f}},
    .mf = {{{0, 1.0f, 1.0f, 0.0f}, {1, 1.0f, 1.0f, 0.0f}, {2, 1.0f, 1.0f, 0.0f}, {3, 1.0f, 1.0f, 0.0f}}},
    .antecedent = {{{{0, 1, 2, 3}}}},
    .consequent = {{{{1.0f, 1.0f, 1.0f, 1.0f, 0.0f}}}},
    .fallback = 42.0f,
};

TEST(AnfisInference, DenormalFiringFallsBack) {
  constexpr anfis::Model m{kUnderflow};
  const anfis::Output o = m.evaluate({1e5f, 1e5f, -1e5f, 1e5f});
  EXPECT_EQ(o.flags, anfis::kNoFiring);
  EXPECT_EQ(o.y, 42.0f);
  // One rule only: at moderate distance the rule still decides (wbar = 1).
  const anfis::Output ok = m.evaluate({10.0f, 10.0f, 10.0f, 10.0f});
  EXPECT_EQ(ok.flags, 0);
  EXPECT_FLOAT_EQ(ok.y, 40.0f);
}

TEST(AnfisInference, InvalidTableNeverEvaluates) {
  anfis::Table<2, 4, 2> bad = kTableA;
  bad.mf[1].b = 0.1f;  // below kBellSlopeMin
  EXPECT_FALSE(anfis::valid(bad));
  const anfis::Model m{bad};
  EXPECT_FALSE(m.valid());
  const anfis::Output o = m.evaluate({1.0f, 2.0f});
  EXPECT_EQ(o.flags, anfis::kRejected);
  EXPECT_EQ(o.y, 0.5f);
  bad = kTableA;
  bad.antecedent[0][1] = 0;  // MF of input 0 used for input 1
  EXPECT_FALSE(anfis::valid(bad));
  bad = kTableA;
  bad.in_min[0] = bad.in_max[0];
  EXPECT_FALSE(anfis::valid(bad));
  bad = kTableA;
  bad.consequent[1][2] = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(anfis::valid(bad));
}

TEST(AnfisInference, NeverNanFromAnyBitPattern) {
  // Random float bit patterns (NaN, Inf, denormals, huge) and random finite
  // values: the output is always finite, and from the rules unless rejected.
  constexpr anfis::Model narrow{kNarrow};
  std::mt19937 g(12345);
  for (int i = 0; i < 200000; ++i) {
    std::array<float, 2> x;
    for (float& v : x) {
      const auto bits = static_cast<std::uint32_t>(g());
      std::memcpy(&v, &bits, sizeof v);
    }
    const anfis::Output o = kModelA.evaluate(x);
    ASSERT_TRUE(std::isfinite(o.y)) << x[0] << " " << x[1];
    const bool finite_in = std::isfinite(x[0]) && std::isfinite(x[1]);
    EXPECT_EQ((o.flags & anfis::kRejected) != 0, !finite_in);
    ASSERT_TRUE(std::isfinite(narrow.evaluate({x[0]}).y));
  }
}

TEST(AnfisMembership, BellMatchesDoubleReference) {
  // mu = 1/(1 + (u^2)^b) against libm in double, over u in [1e-6, 1e4] and
  // b in [0.5, 16], from the same float u and b. The float exponent
  // y = b log2(u^2) carries an absolute rounding error ~6e-8 |y|, so the
  // relative error of mu grows with |y|: below 2e-6 while mu >= 1e-6
  // (|y| < 20), below 1e-5 down to mu = 1e-30 (|y| = 100).
  std::mt19937 g(7);
  std::uniform_real_distribution<double> lu(-6.0, 4.0), lb(0.5, 16.0);
  double worst_near = 0.0, worst_far = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const auto uf = static_cast<float>(std::pow(10.0, lu(g)));
    const auto bf = static_cast<float>(lb(g));
    const auto vf = uf * uf;
    const double want = 1.0 / (1.0 + std::pow(static_cast<double>(vf), static_cast<double>(bf)));
    const float got = anfis::bell_of_square(vf, bf);
    if (want < 1e-30) continue;
    const double rel = std::fabs(static_cast<double>(got) - want) / want;
    (want >= 1e-6 ? worst_near : worst_far) = std::max(want >= 1e-6 ? worst_near : worst_far, rel);
  }
  EXPECT_LT(worst_near, 2e-6);
  EXPECT_LT(worst_far, 1e-5);
}

TEST(AnfisMembership, EdgeValues) {
  EXPECT_EQ(anfis::bell_of_square(0.0f, 2.0f), 1.0f);
  EXPECT_EQ(anfis::bell_of_square(1.0f, 3.7f), 0.5f);  // |u| = 1: mu = 1/2 for every b
  EXPECT_EQ(anfis::bell_of_square(std::numeric_limits<float>::infinity(), 2.0f), 0.0f);
  EXPECT_EQ(anfis::bell_of_square(std::numeric_limits<float>::quiet_NaN(), 2.0f), 0.0f);
  EXPECT_EQ(anfis::bell_of_square(1e-30f, 0.5f), 1.0f);
  EXPECT_EQ(anfis::bell_of_square(3e38f, 16.0f), 0.0f);
  EXPECT_EQ(anfis::bell_of_square(2.0f, std::numeric_limits<float>::quiet_NaN()), 0.0f);
  // log2/exp2 exact at powers of two.
  EXPECT_EQ(anfis::detail::log2_fast(8.0f), 3.0f);
  EXPECT_EQ(anfis::detail::exp2_fast(-3.0f), 0.125f);
  EXPECT_FLOAT_EQ(anfis::detail::exp2_fast(0.5f), 1.41421356f);
}

}  // namespace
