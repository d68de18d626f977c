// Generalized bell membership function and its float log2/exp2 (see
// membership.hpp for the accuracy and cost of each).
#include "anfis/membership.hpp"

#include <bit>
#include <cstdint>

namespace anfis {
namespace detail {

float log2_fast(float x) { return inl::log2_inline(x); }
float exp2_fast(float y) { return inl::exp2_inline(y); }

}  // namespace detail

}  // namespace anfis
