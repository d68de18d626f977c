#pragma once
// First-order Takagi-Sugeno ANFIS inference on a constant table (thesis
// §4.1.2, Fig 4.1.2, eq 4.1.8-4.1.11), for the probe path: float, sized at
// compile time (N inputs, M membership functions, R rules), no heap, no
// exceptions, never NaN/Inf (DESIGN.md §3).
//
//   layer 1  mu_m = 1 / (1 + |(x_j - c_m)/a_m|^(2 b_m))      generalized bell
//   layer 2  w_i  = prod_j mu_{A(i,j)}(x_j)                  product (AND = prod)
//   layer 3  wbar_i = w_i / sum_k w_k                        eq 4.1.10
//   layer 4  wbar_i * f_i, f_i = p_i1 x_1 + ... + p_iN x_N + r_i   eq 4.1.8, 4.1.11
//   layer 5  y = sum_i wbar_i f_i
//
// More: anfis/README.md "Header notes", sugeno.hpp.
#include <array>
#include <cstddef>
#include <cstdint>

#include "anfis/membership.hpp"

namespace anfis {

/// One generalized bell MF on one input: mu = 1/(1+|(x-c)/a|^(2b)), the
/// parameter names and order of MATLAB's gbellmf [a b c].
struct Bell {
  std::uint8_t input;  ///< index of the input it reads, 0..N-1
  float a;             ///< half-width at mu = 1/2, same unit as the input, > 0
  float b;             ///< slope, dimensionless, in [kBellSlopeMin, kBellSlopeMax]
  float c;             ///< centre, same unit as the input
};

/// The constant table of one first-order Sugeno model. probe-train writes
/// these as `inline constexpr` aggregates; see anfis/README.md.
template <std::size_t N, std::size_t M, std::size_t R>
struct Table {
  static_assert(N >= 1 && N <= 16, "1..16 inputs");
  static_assert(M >= N && M <= 255, "at least one MF per input, indices fit in uint8_t");
  static_assert(R >= 1 && R <= 255, "1..255 rules");
  static constexpr std::size_t kInputs = N;
  static constexpr std::size_t kMfs = M;
  static constexpr std::size_t kRules = R;

  std::array<float, N> in_min;  ///< trained range of each input (clamp limits)
  std::array<float, N> in_max;
  std::array<Bell, M> mf;
  /// antecedent[i][j]: index into mf of rule i's MF on input j (eq 4.1.8:
  /// "if In_1 is A_i and In_2 is B_i ...").
  std::array<std::array<std::uint8_t, N>, R> antecedent;
  /// consequent[i] = {p_i1, ..., p_iN, r_i}: f_i = sum_j p_ij x_j + r_i.
  std::array<std::array<float, N + 1>, R> consequent;
  /// Output for a rejected input or when no rule fires (mean training target).
  float fallback;
};

/// The antecedents of a clustered model: rule i takes the i-th MF of every
/// input, input j's R MFs standing at mf[j*R .. j*R + R-1] (the .fis order).
/// probe-train writes this call instead of the list when a table has it.
template <std::size_t N, std::size_t R>
constexpr std::array<std::array<std::uint8_t, N>, R> one_mf_per_rule() {
  static_assert(N * R <= 255, "MF indices fit in uint8_t");
  std::array<std::array<std::uint8_t, N>, R> a{};
  for (std::size_t i = 0; i < R; ++i) {
    for (std::size_t j = 0; j < N; ++j) a[i][j] = static_cast<std::uint8_t>(j * R + i);
  }
  return a;
}

/// Bits of Output::flags.
enum Flag : std::uint8_t {
  kClamped = 1u << 0,   ///< at least one input was outside the trained range and clamped
  kNoFiring = 1u << 1,  ///< total firing strength below kMinFiring: y = fallback
  kRejected = 1u << 2,  ///< an input was NaN or Inf: y = fallback
};

struct Output {
  float y = 0.0f;
  std::uint8_t flags = 0;
  /// True when y came from the rules (possibly at a clamped input).
  constexpr bool from_rules() const { return (flags & (kNoFiring | kRejected)) == 0; }
};

/// Total firing strength below which the normalisation of eq 4.1.10 is not
/// trusted. Far above FLT_MIN so denormals never reach the division.
inline constexpr float kMinFiring = 1.0e-30f;

namespace detail {
constexpr bool finite(float x) { return x == x && x <= 3.40282347e38f && x >= -3.40282347e38f; }
}  // namespace detail

/// Checks a table (usable in static_assert): finite entries, in_min < in_max,
/// a > 0 with finite 1/a, b in [kBellSlopeMin, kBellSlopeMax], every rule
/// pointing at an MF of the right input, finite fallback.
template <std::size_t N, std::size_t M, std::size_t R>
constexpr bool valid(const Table<N, M, R>& t) {
  for (std::size_t j = 0; j < N; ++j) {
    if (!detail::finite(t.in_min[j]) || !detail::finite(t.in_max[j]) || !(t.in_min[j] < t.in_max[j])) return false;
  }
  for (const Bell& m : t.mf) {
    if (m.input >= N || !detail::finite(m.a) || !detail::finite(m.c) || !(m.a >= 1.0e-30f)) return false;
    if (!(m.b >= kBellSlopeMin && m.b <= kBellSlopeMax)) return false;
  }
  for (std::size_t i = 0; i < R; ++i) {
    for (std::size_t j = 0; j < N; ++j) {
      const std::size_t k = t.antecedent[i][j];
      if (k >= M || t.mf[k].input != j) return false;
    }
    for (float p : t.consequent[i]) {
      if (!detail::finite(p)) return false;
    }
  }
  return detail::finite(t.fallback);
}

/// The evaluator: a Table plus the reciprocal widths, built at compile time:
///   inline constexpr anfis::Model model{anfis::models::demo_sinc2d};
///   static_assert(model.valid());
///   anfis::Output o = model.evaluate({x1, x2});
/// Cost per call (float ops, counted in anfis/README.md):
///   M * (2 div + 16 mul + 17 add + 4 cmp)  +  R * (2N mul + N+2 add)  +  1 div,
/// and with every b == 2 (slope2(), probe-train --fixed-slope 2) layer 1 is
///   M * (3 mul + 2 add), with one division per rule in layer 2 when R <= M
///   (M divisions in layer 1 otherwise).
template <std::size_t N, std::size_t M, std::size_t R>
class Model {
 public:
  using TableType = Table<N, M, R>;
  static constexpr std::size_t kInputs = N;
  static constexpr std::size_t kMfs = M;
  static constexpr std::size_t kRules = R;

  constexpr explicit Model(const TableType& t) : t_(t), valid_(anfis::valid(t)) {
    for (std::size_t m = 0; m < M; ++m) {
      inv_a_[m] = valid_ ? 1.0f / t.mf[m].a : 0.0f;
      if (t.mf[m].b != 2.0f) slope2_ = false;
    }
  }

  /// False if the table failed valid(): evaluate() then always returns the
  /// fallback (0 if even that is not finite) with kRejected.
  constexpr bool valid() const { return valid_; }
  /// True when every MF has b == 2 exactly (probe-train --fixed-slope 2):
  /// layer 1 is then mu = 1/(1 + v*v), v = u^2, with no log2/exp2.
  constexpr bool slope2() const { return slope2_; }
  constexpr const TableType& table() const { return t_; }

  Output evaluate(const std::array<float, N>& x) const {
    std::array<float, R> wbar;
    return evaluate(x, wbar);
  }

  /// Same, also returning the normalised firing strengths wbar_i (eq 4.1.10),
  /// all zero when y is the fallback.
  Output evaluate(const std::array<float, N>& x_in, std::array<float, R>& wbar) const {
    Output out;
    wbar.fill(0.0f);
    if (!valid_) {
      out.y = detail::finite(t_.fallback) ? t_.fallback : 0.0f;
      out.flags = kRejected;
      return out;
    }
    std::array<float, N> x;
    for (std::size_t j = 0; j < N; ++j) {
      float v = x_in[j];
      if (!detail::finite(v)) {
        out.y = t_.fallback;
        out.flags = kRejected;
        return out;
      }
      if (v < t_.in_min[j]) {
        v = t_.in_min[j];
        out.flags |= kClamped;
      } else if (v > t_.in_max[j]) {
        v = t_.in_max[j];
        out.flags |= kClamped;
      }
      x[j] = v;
    }
    // Layer 1: every MF once (grid partitions share MFs between rules).
    // With b = 2 and no more rules than MFs (every clustered table) the
    // array holds 1/mu = 1 + v^2 instead of mu, and layer 2 takes a rule's
    // firing strength as 1 / prod(1 + v^2): one division per rule instead
    // of one per MF (R of them instead of M = N R; a VDIV is 14 cycles on
    // the M4). The product is >= 1, so the division is always defined; it
    // overflows to +Inf only far outside the MFs, where w = 0 is right.
    constexpr bool kPerRuleDivision = R <= M;
    const bool inverse = slope2_ && kPerRuleDivision;
    std::array<float, M> mu;
    if (slope2_) {
      // b = 2: |u|^(2b) = (u^2)^2, four basic operations and a division,
      // exact where bell_of_square carries its ~1e-6 log2/exp2 error (tested
      // against it). v*v overflows to +Inf only far outside the MF, where
      // 1/(1 + Inf) = 0 is the right mu.
      for (std::size_t m = 0; m < M; ++m) {
        const Bell& b = t_.mf[m];
        const float u = (x[b.input] - b.c) * inv_a_[m];
        const float v = u * u;
        const float q = 1.0f + v * v;
        mu[m] = inverse ? q : 1.0f / q;
      }
    } else {
      for (std::size_t m = 0; m < M; ++m) {
        const Bell& b = t_.mf[m];
        const float u = (x[b.input] - b.c) * inv_a_[m];
        mu[m] = bell_of_square(u * u, b.b);
      }
    }
    // Layers 2-5: w_i = prod mu (layer 2), f_i (eq 4.1.8/4.1.9),
    // y = sum w_i f_i / sum w_i (eq 4.1.10, 4.1.11, layer 5).
    float sum_w = 0.0f, sum_wf = 0.0f;
    for (std::size_t i = 0; i < R; ++i) {
      float w = mu[t_.antecedent[i][0]];
      for (std::size_t j = 1; j < N; ++j) w *= mu[t_.antecedent[i][j]];
      if (inverse) w = 1.0f / w;
      const std::array<float, N + 1>& p = t_.consequent[i];
      float f = p[N];
      for (std::size_t j = 0; j < N; ++j) f += p[j] * x[j];
      wbar[i] = w;
      sum_w += w;
      sum_wf += w * f;
    }
    if (!(sum_w >= kMinFiring)) {
      wbar.fill(0.0f);
      out.y = t_.fallback;
      out.flags |= kNoFiring;
      return out;
    }
    const float inv = 1.0f / sum_w;
    const float y = sum_wf * inv;
    if (!detail::finite(y)) {  // unreachable for a valid table; kept as the last guard
      wbar.fill(0.0f);
      out.y = t_.fallback;
      out.flags |= kNoFiring;
      return out;
    }
    for (float& w : wbar) w *= inv;
    out.y = y;
    return out;
  }

 private:
  TableType t_;
  bool valid_;
  bool slope2_ = true;
  std::array<float, M> inv_a_{};
};

template <std::size_t N, std::size_t M, std::size_t R>
Model(const Table<N, M, R>&) -> Model<N, M, R>;

}  // namespace anfis
