// OrientationCore's tests of a sample that is to re-anchor a unit's gyro
// source after a gap (Settings::reanchor_*): the field is the Earth's as the
// unit saw it at its start rest, it is still, and the other unit's
// magnetometer agrees where it is a witness.
#include <cmath>

#include "fusion/angles.hpp"
#include "fusion/orientation.hpp"

namespace fusion {

bool OrientationCore::earth_field(const UnitState& st, const Vec3f& f, const Vec3f& m) const {
  if (!st.have_field_ref) return true;  // no reference to judge by: the sample's field stands
  const AttitudeFix fix = attitude_fix(f, m, 0.0f, s_.limits);
  return fix.heading_frame_valid() &&
         std::fabs(fix.field_mgauss - st.ref_field_mgauss) <= s_.reanchor_field_frac * st.ref_field_mgauss &&
         std::fabs(fix.dip_deg - st.ref_dip_deg) <= s_.reanchor_dip_deg;
}

bool OrientationCore::field_still(UnitState& st, const Vec3f& m, const Vec3f& w) const {
  if (!(s_.reanchor_still_s > 0.0f)) return true;
  if (st.still_ticks > 0) {
    const Vec3f wr = kRadPerDeg_f * (w - st.gyro.bias_dps());
    st.still_field = st.still_field + s_.dt_s * cross(st.still_field, wr);
  }
  if (st.still_ticks == 0 || !(norm(m - st.still_field) <= s_.reanchor_still_mgauss)) {
    st.still_field = m;  // a new run from this sample
    st.still_ticks = 0;
  }
  if (st.still_ticks < 0xFFFFFFFFu) ++st.still_ticks;
  return static_cast<float>(st.still_ticks - 1u) * s_.dt_s >= s_.reanchor_still_s;
}

bool OrientationCore::partner_agrees(std::size_t u, float mag_azimuth_deg) const {
  if (s_.reanchor_mag_agree_deg <= 0.0f) return true;
  const std::size_t p = u == kUnitA ? kUnitB : kUnitA;
  const UnitState& ps = unit_[p];
  const UnitOutput& pu = out_.unit[p];
  const AzimuthOutput& pm = out_[p == kUnitA ? AzimuthSource::mag_a : AzimuthSource::mag_b];
  // A reads B's figures from the tick before (B updates after A).
  const bool witness = pu.present && pm.valid &&
                       (!ps.have_field_ref ||
                        (std::fabs(pu.field_mgauss - ps.ref_field_mgauss) <= s_.reanchor_field_frac * ps.ref_field_mgauss &&
                         std::fabs(pu.dip_deg - ps.ref_dip_deg) <= s_.reanchor_dip_deg));
  return !witness || std::fabs(circular_diff_deg(mag_azimuth_deg, pm.azimuth_deg)) <= s_.reanchor_mag_agree_deg;
}

}  // namespace fusion
