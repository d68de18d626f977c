#pragma once
// Where a model's training data lie (probe path): an occupancy grid over its
// inputs, written by probe-train (fit --coverage-cells) beside the model's
// table as generated/NAME_coverage.hpp. A cell is covered when at least
// min_rows rows of the training data fall in it.
//
// Why: a clustered Sugeno model between or beyond its clusters is the linear
// consequents of the nearest rules carried on, not anything the data taught;
// the table's clamp to [in_min, in_max] does not catch a gap inside that
// range (a heading the training runs never took). A caller asks covered()
// and stands the model down where it is false.
//
// Float maths, no heap, constexpr tables; covered() is false (never NaN, never
// out of the bit array) for any input, non-finite ones included.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace anfis {

/// One input's cells: `cells` equal cells over [lo, hi].
struct CoverageAxis {
  float lo = 0.0f;
  float hi = 1.0f;         ///< circular: lo + the period (360 for a heading in degrees)
  uint16_t cells = 1;
  bool circular = false;   ///< the input wraps by hi - lo (an angle); else outside [lo, hi] is uncovered
};

/// N inputs, W 32-bit words of cell bits: cell k is bit k % 32 of word k / 32,
/// k in odometer order with the last input fastest.
template <std::size_t N, std::size_t W>
struct Coverage {
  std::array<CoverageAxis, N> axis{};
  std::array<uint32_t, W> bits{};
  uint32_t min_rows = 1;  ///< rows a cell needed to count as covered (provenance)

  constexpr std::size_t cell_count() const {
    std::size_t n = 1;
    for (const CoverageAxis& a : axis) n *= static_cast<std::size_t>(a.cells);
    return n;
  }

  /// The flat cell index of x, or -1: a non-finite input, a linear input
  /// outside [lo, hi].
  long cell(const std::array<float, N>& x) const {
    long k = 0;
    for (std::size_t j = 0; j < N; ++j) {
      const CoverageAxis& a = axis[j];
      const float v = x[j];
      if (!(v == v) || v > 3.40282347e38f || v < -3.40282347e38f) return -1;
      float t = (v - a.lo) / (a.hi - a.lo);
      if (a.circular) {
        t -= std::floor(t);  // [0, 1]; 1 only by rounding, caught below
      } else if (!(t >= 0.0f && t <= 1.0f)) {
        return -1;
      }
      // t is in [0, 1], so the product is a small non-negative number.
      auto i = static_cast<long>(t * static_cast<float>(a.cells));
      if (i >= static_cast<long>(a.cells)) i = static_cast<long>(a.cells) - 1;
      if (i < 0) i = 0;
      k = k * static_cast<long>(a.cells) + i;
    }
    return k;
  }

  /// True when x falls in a covered cell.
  bool covered(const std::array<float, N>& x) const {
    const long k = cell(x);
    if (k < 0 || static_cast<std::size_t>(k) >= 32u * W) return false;
    const auto u = static_cast<std::size_t>(k);
    return ((bits[u / 32u] >> (u % 32u)) & 1u) != 0u;
  }
};

/// Checks a coverage table (usable in static_assert): finite lo < hi, at
/// least one cell an axis, every cell a bit, no bit beyond the last cell.
template <std::size_t N, std::size_t W>
constexpr bool valid(const Coverage<N, W>& c) {
  std::size_t n = 1;
  for (const CoverageAxis& a : c.axis) {
    const bool finite_lo = a.lo == a.lo && a.lo <= 3.40282347e38f && a.lo >= -3.40282347e38f;
    const bool finite_hi = a.hi == a.hi && a.hi <= 3.40282347e38f && a.hi >= -3.40282347e38f;
    if (!finite_lo || !finite_hi || !(a.lo < a.hi) || a.cells == 0) return false;
    n *= static_cast<std::size_t>(a.cells);
  }
  if (n > 32u * W) return false;
  for (std::size_t k = n; k < 32u * W; ++k) {
    if (((c.bits[k / 32u] >> (k % 32u)) & 1u) != 0u) return false;
  }
  return true;
}

}  // namespace anfis
