#include "probe_sim/magnet.hpp"

#include <algorithm>
#include <cmath>

namespace probe::sim {

Vec3 dipole_field_mgauss(const Vec3& m, const Vec3& r) {
  const double n = norm(r);
  const Vec3 rh = n > 0.0 ? (1.0 / n) * r : Vec3{1, 0, 0};
  const double d = std::max(n, 0.005);  // closer than 5 mm is inside the magnet
  return (1.0 / (d * d * d)) * (3.0 * dot(m, rh) * rh - m);
}

namespace {
/// Offset of the magnet from its final place during approach/removal, as a
/// fraction of approach_distance (1 = far away, 0 = in place). Quintic blend.
double away_fraction(const MagnetSpec& m, double t) {
  if (!m.windowed) return 0.0;
  if (t <= m.t_on_s || t >= m.t_off_s) return -1.0;  // absent
  const double ramp = std::min(m.ramp_s, 0.5 * (m.t_off_s - m.t_on_s));
  if (ramp <= 0.0) return 0.0;
  if (t < m.t_on_s + ramp) return 1.0 - blend_eval(Blend::kQuintic, (t - m.t_on_s) / ramp).pos;
  if (t > m.t_off_s - ramp) return blend_eval(Blend::kQuintic, (t - (m.t_off_s - ramp)) / ramp).pos;
  return 0.0;
}
}  // namespace

Vec3 MagnetField::at_unit(const BodyState& s, int unit) const {
  Vec3 total;
  for (const MagnetSpec& m : magnets_) {
    const double away = away_fraction(m, s.t_s);
    if (away < 0.0) continue;
    Vec3 dir = m.approach_dir;
    if (norm(dir) == 0.0) {
      // Default approach: sensor-frame magnets come in radially from the IMU,
      // earth-fixed ones are lowered from above (NED up = -D).
      dir = m.frame == MagnetFrame::kSensor ? normalized(m.position_m) : Vec3{0, 0, -1};
    }
    const Vec3 pos = m.position_m + (away * m.approach_distance_m) * normalized(dir);
    // Everything in the common sensor axes (both IMUs are aligned).
    // IMU offsets from the reference point: (rho, 0, 0) on the arm, the lever
    // arms of a general rigid body (BodyState::unit_offset_s).
    Vec3 mag_pos_s, moment_s;
    const Vec3 unit_pos_s = s.unit_offset_s(unit);
    if (m.frame == MagnetFrame::kSensor) {
      mag_pos_s = s.unit_offset_s(m.anchor_unit) + pos;  // relative to the reference point
      moment_s = m.moment_am2 * normalized(m.moment_dir);
    } else {
      mag_pos_s = s.R * (pos - s.ref_pos_m);
      moment_s = m.moment_am2 * normalized(s.R * m.moment_dir);
    }
    const int n = std::max(1, m.stack_count);
    const Vec3 axis = normalized(moment_s);
    for (int k = 0; k < n; ++k) {
      const double off = (static_cast<double>(k) - 0.5 * static_cast<double>(n - 1)) * m.stack_pitch_m;
      const Vec3 p = mag_pos_s + off * axis;
      total += dipole_field_mgauss((1.0 / static_cast<double>(n)) * moment_s, unit_pos_s - p);
    }
  }
  return total;
}

Vec3 FieldOffsets::at_unit(double t, int unit) const {
  Vec3 total;
  for (const FieldOffsetSpec& o : offsets_) {
    if (o.unit != unit || t <= o.start_s) continue;
    if (o.end_s >= 0.0 && t >= o.end_s) continue;
    double w = o.ramp_s > 0.0 ? blend_eval(Blend::kQuintic, (t - o.start_s) / o.ramp_s).pos : 1.0;
    if (o.end_s >= 0.0 && o.ramp_s > 0.0 && t > o.end_s - o.ramp_s) {
      w = std::min(w, 1.0 - blend_eval(Blend::kQuintic, (t - (o.end_s - o.ramp_s)) / o.ramp_s).pos);
    }
    total += w * o.offset_mgauss;
  }
  return total;
}

}  // namespace probe::sim
