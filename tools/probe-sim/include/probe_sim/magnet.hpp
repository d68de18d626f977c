#pragma once
// Magnetic disturbance sources (thesis §3.1, eq 3.1.1-3.1.2, Table 3.1.1).
//
// A permanent magnet is a point dipole, or a stack of `stack_count` equal
// dipoles spaced `stack_pitch_m` along the moment and centred on `position_m`:
//   B = mu0/(4 pi) (3 (m.r^) r^ - m) / |r|^3,  in mgauss: (3 (m.r^) r^ - m)/|r|^3
// with m in A m^2 and r in m (mu0/4pi = 1e-7 T m/A, 1 mgauss = 1e-7 T).
//
// Calibration (README.md "Magnet"): the thesis's six stacked magnets give
// 4.16e5 nT at 50 mm on the collinear axis. Its Table 3.1.1 falls by 13.9x from
// 50 to 200 mm, slower than r^-3 from the face (64x): the stack's magnetic
// centre lies behind its face. A single dipole whose centre is 57 mm behind the
// face matches 4.16e5 nT at 50 mm and Table 3.1.1 within +4/-6 % from 50 to
// 200 mm (+16 % at 250 mm; beyond 300 mm the table carries the background
// subtraction error, it turns negative at 500 mm). That gives
//   m = 4.16e5 nT * (0.107 m)^3 / (200 nT m^3/(A m^2)) = 2.548 A m^2.
// Six separate dipoles along the stack fall faster than the table near it, so
// the default is stack_count = 1 with the moment of the whole stack.
#include <string>
#include <vector>

#include "probe_sim/kinematics.hpp"
#include "probe_sim/vec3.hpp"

namespace probe::sim {

constexpr double kThesisMagnetMomentAm2 = 2.548;   ///< six stacked magnets, see above
constexpr double kThesisMagnetCentreBehindFace_m = 0.057;

/// Field of one dipole (moment m_am2, A m^2) at offset r_m from it, in mgauss.
Vec3 dipole_field_mgauss(const Vec3& m_am2, const Vec3& r_m);

enum class MagnetFrame { kSensor, kEarth };

struct MagnetSpec {
  MagnetFrame frame = MagnetFrame::kSensor;
  int anchor_unit = 1;          ///< sensor frame: the IMU (0 = A, 1 = B) it is held at
  Vec3 position_m;              ///< dipole centre: offset from the anchor IMU in its sensor
                                ///< axes, or NED position (rig/field origin) when earth-fixed
  Vec3 moment_dir{0, 1, 0};     ///< direction of m, in the same frame
  double moment_am2 = kThesisMagnetMomentAm2;
  int stack_count = 1;
  double stack_pitch_m = 0.019;
  bool windowed = false;        ///< false: present for the whole run
  double t_on_s = 0.0;          ///< start of approach (field 0 before)
  double t_off_s = 0.0;         ///< end of removal (field 0 after)
  double ramp_s = 0.5;          ///< approach/removal duration inside [t_on, t_off]
  Vec3 approach_dir;            ///< direction it comes from (same frame); zero = default
  double approach_distance_m = 1.5;  ///< how far away it starts and ends
  int station = -1;             ///< field runs: in place while the cart stops at this
                                ///< station (the simulator sets t_on/t_off from it)
};

/// A constant field offset on one magnetometer in its sensor axes (drill-string
/// magnetisation: a field along x_s that the calibration did not see). It
/// appears at start_s, growing over ramp_s (quintic), and stays to the end of
/// the run, or to end_s (falling over ramp_s before it). It adds to the Earth
/// field before the soft-iron matrix, as a magnet's field does.
struct FieldOffsetSpec {
  int unit = 1;                 ///< 0 = A, 1 = B
  Vec3 offset_mgauss;           ///< sensor axes
  double start_s = 0.0;
  double ramp_s = 1.0;
  double end_s = -1.0;          ///< < 0: stays to the end
};

class FieldOffsets {
 public:
  explicit FieldOffsets(std::vector<FieldOffsetSpec> offsets) : offsets_(std::move(offsets)) {}
  Vec3 at_unit(double t_s, int unit) const;
  bool empty() const { return offsets_.empty(); }

 private:
  std::vector<FieldOffsetSpec> offsets_;
};

/// Total disturbance field in sensor axes at each IMU, mgauss.
class MagnetField {
 public:
  explicit MagnetField(std::vector<MagnetSpec> magnets) : magnets_(std::move(magnets)) {}
  /// Field at IMU `unit` (sensor axes) for the arm state `s`.
  Vec3 at_unit(const BodyState& s, int unit) const;
  bool empty() const { return magnets_.empty(); }

 private:
  std::vector<MagnetSpec> magnets_;
};

}  // namespace probe::sim
