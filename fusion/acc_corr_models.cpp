// Binds the trained acceleration-correction tables (anfis/generated/
// acc_corr_{x,y,z}.hpp, written by probe-train from anfis/models/manifest.txt)
// to fusion/acc_correction.hpp's model slots. Tables that do not exist yet (a
// retraining from scratch, scripts/train-models.sh round 1) leave the slots
// empty: the correction is then the kinematic prediction (kAccCorrNoModel).
#include <array>
#include <type_traits>

#include "fusion/acc_correction.hpp"

#if __has_include("acc_corr_x.hpp") && __has_include("acc_corr_y.hpp") && __has_include("acc_corr_z.hpp")
#include "acc_corr_x.hpp"
#include "acc_corr_y.hpp"
#include "acc_corr_z.hpp"
#define PROBE_HAVE_ACC_CORR_MODELS 1
#endif

namespace fusion {

#ifdef PROBE_HAVE_ACC_CORR_MODELS
namespace {
/// A generated model as a read-only copy (same values): GCC 12 puts the
/// first `inline constexpr anfis::Model` of a shape in writable .data (RAM
/// on the M4), a copy of the complete type in .rodata (slf_models.cpp).
template <const auto& kModel>
constexpr std::remove_cvref_t<decltype(kModel)> kReadOnly{kModel};

/// One model call: the signed residual (g) and the guard flags.
template <const auto& kModel>
float run(const std::array<float, kAccCorrFeatureCount>& x, uint32_t& flags) {
  static_assert(kModel.valid(), "acc_corr table failed anfis::valid()");
  const anfis::Output o = kReadOnly<kModel>.evaluate(x);
  if (o.flags & anfis::kClamped) flags |= kAccCorrModelClamped;
  if (!o.from_rules()) flags |= kAccCorrModelFallback;
  return o.y;
}
}  // namespace
#endif

const AccCorrModels& trained_acc_corr_models() {
#ifdef PROBE_HAVE_ACC_CORR_MODELS
  namespace m = anfis::models;
  static constexpr AccCorrModels kModels{{&run<m::acc_corr_x>, &run<m::acc_corr_y>, &run<m::acc_corr_z>}};
#else
  static constexpr AccCorrModels kModels{};
#endif
  return kModels;
}

}  // namespace fusion
