// Binds the trained SLF / SL-KF tables (anfis/generated/, written by
// probe-train from anfis/models/manifest.txt) to the model slots of
// fusion/slf.hpp and fusion/slkf.hpp. A table that does not exist (a fresh
// retraining from scratch, scripts/train-models.sh round 1) leaves its slot
// empty: the SLF then weighs that kind equally (kSlfUntrained) and the SL-KF
// uses its no-model variances (kSlkfUntrained).
#include <array>
#include <type_traits>

#include "fusion/slf.hpp"
#include "fusion/slkf.hpp"

#if __has_include("slf_mag.hpp")
#include "slf_acc_azimuth.hpp"
#include "slf_gyro.hpp"
#include "slf_incl_acc.hpp"
#include "slf_incl_gyro.hpp"
#include "slf_mag.hpp"
#include "slf_rate_az_angle.hpp"
#include "slf_rate_az_gyro.hpp"
#include "slf_rate_inc_angle.hpp"
#include "slf_rate_inc_gyro.hpp"
#define PROBE_HAVE_SLF_MODELS 1
#endif
#if __has_include("slkf_q_az.hpp")
#include "slkf_q_az.hpp"
#include "slkf_q_inc.hpp"
#include "slkf_r_az.hpp"
#include "slkf_r_inc.hpp"
#define PROBE_HAVE_SLKF_MODELS 1
#endif

namespace fusion {

namespace {

/// A generated model as a read-only copy (same values). GCC 12 leaves an
/// `inline constexpr anfis::Model name{table};` whose deduced Model type is
/// first instantiated by that declaration in writable .data: on the M4 that
/// is RAM for the first model of each shape. The copy has a complete type
/// and goes to .rodata; the generated objects themselves are then not used.
template <const auto& kModel>
constexpr std::remove_cvref_t<decltype(kModel)> kReadOnly{kModel};

/// One model call: the ANFIS output (an expected |error|, so negative values
/// of the linear consequents are cut at 0) and its guard flags.
template <const auto& kModel, std::size_t N>
float run(const std::array<float, N>& x, uint8_t& flags) {
  const anfis::Output o = kReadOnly<kModel>.evaluate(x);
  if (o.flags & anfis::kClamped) flags |= kModelClamped;
  if (!o.from_rules()) flags |= kModelFallback;
  return o.y > 0.0f ? o.y : 0.0f;
}

/// The azimuth error models: trained on the squashed error (slf.hpp).
template <const auto& kModel, std::size_t N>
float run_squashed(const std::array<float, N>& x, uint8_t& flags) {
  return unsquash_error(run<kModel, N>(x, flags));
}

}  // namespace

const SlfModels& trained_slf_models() {
#ifdef PROBE_HAVE_SLF_MODELS
  namespace m = anfis::models;
  static constexpr SlfModels kModels{
      &run_squashed<m::slf_mag, kMagFeatureCount>,
      &run_squashed<m::slf_gyro, kGyroFeatureCount>,
      &run_squashed<m::slf_acc_azimuth, kAccAzFeatureCount>,
      &run<m::slf_incl_acc, kInclAccFeatureCount>,
      &run<m::slf_incl_gyro, kInclGyroFeatureCount>,
      &run<m::slf_rate_az_gyro, kRateGyroFeatureCount>,
      &run<m::slf_rate_az_angle, kRateAngleFeatureCount>,
      &run<m::slf_rate_inc_gyro, kRateGyroFeatureCount>,
      &run<m::slf_rate_inc_angle, kRateAngleFeatureCount>,
  };
#else
  static constexpr SlfModels kModels{};
#endif
  return kModels;
}

const SlkfModels& trained_slkf_models() {
#ifdef PROBE_HAVE_SLKF_MODELS
  namespace m = anfis::models;
  static constexpr SlkfModels kModels{
      &run<m::slkf_q_az, kSlkfQFeatureCount>,
      &run<m::slkf_r_az, kSlkfRFeatureCount>,
      &run<m::slkf_q_inc, kSlkfQFeatureCount>,
      &run<m::slkf_r_inc, kSlkfRFeatureCount>,
  };
#else
  static constexpr SlkfModels kModels{};
#endif
  return kModels;
}

}  // namespace fusion
