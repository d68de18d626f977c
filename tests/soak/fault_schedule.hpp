#pragma once
// The fault soak's schedule: every fault the simulated ADIS16448 can play
// (hal::sim::Adis16448Faults), at random times and for random durations, on
// IMU A, IMU B or both, drawn from a seeded std::mt19937 so a run is the
// same every time. FaultInjector sets the chips' faults as simulated time
// passes and clears each when its time is up (the unit is then free to
// come back).
#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "hal/sim/adis16448_sim.hpp"

namespace soak {

enum class FaultKind : uint8_t {
  kCorruptBursts,   ///< one data bit flipped in the next N bursts (their CRC fails)
  kBadCrc,          ///< a wrong CRC word in the next N bursts (a long run of them: a CRC storm)
  kCorruptFrames,   ///< one MISO bit flipped in the next N register frames
  kStuck,           ///< output registers frozen, data-ready still toggling
  kDead,            ///< no answer at all (MISO 0x0000 or 0xFFFF), no data-ready
  kNoDataReady,     ///< the chip samples but its data-ready line stays low
  kForceDiag,       ///< DIAG_STAT error bits set while the fault lasts
  kWrongProdId,     ///< the chip drops out, then answers with a wrong PROD_ID at every re-init
  kSelfTestFails,   ///< the chip drops out, then every self-test fails while the fault lasts
};
inline constexpr int kFaultKinds = 9;
const char* to_string(FaultKind k);

/// Which chips a fault hits (bit 0: IMU A, bit 1: IMU B).
inline constexpr uint8_t kUnitA = 1u, kUnitB = 2u, kBothUnits = 3u;

struct Fault {
  double start_s = 0.0;  ///< simulated time the fault starts
  double end_s = 0.0;    ///< and clears (for the N-burst or N-frame kinds, about when the N are used)
  FaultKind kind = FaultKind::kDead;
  uint8_t units = kUnitA;
  uint32_t count = 0;        ///< N of the N-burst / N-frame kinds
  uint16_t value = 0;        ///< DIAG bits, wrong PROD_ID or dead MISO word
};

struct FaultScheduleSettings {
  uint32_t seed = 0;
  double first_s = 0.0;      ///< no fault starts before (the probe's warm-up)
  double last_s = 0.0;       ///< every fault has cleared by then (time for the units to come back)
  double mean_gap_s = 60.0;  ///< mean time between fault starts (exponential)
  double max_duration_s = 60.0;
  double both_share = 0.2;   ///< share of faults on both units at once (the rest split A / B)
};

class FaultSchedule {
 public:
  /// Draws the schedule. The first kFaultKinds faults are every kind once,
  /// in a random order, so even a short run plays each (and the first dead
  /// fault takes both units for at least 3 s); later kinds are uniform.
  /// Faults may overlap, on one unit or across both.
  explicit FaultSchedule(const FaultScheduleSettings& s);
  const std::vector<Fault>& faults() const { return faults_; }
  std::array<uint32_t, kFaultKinds> count_per_kind() const;
  uint32_t on_both() const;  ///< faults hitting both units at once
  /// Faults whose start falls inside another fault on the other unit.
  uint32_t overlapping_other_unit() const;
  /// "faults 1440 (corrupt bursts 160, ...), both units 290, overlapping the other unit 180".
  std::string summary() const;

 private:
  std::vector<Fault> faults_;
};

/// Applies a schedule to the chips as time passes.
class FaultInjector {
 public:
  FaultInjector(const FaultSchedule& schedule, hal::sim::Adis16448Faults* a, hal::sim::Adis16448Faults* b);
  /// Brings the chips' faults to simulated time `t_s` (call every tick, t_s
  /// not decreasing).
  void advance(double t_s);
  /// Faults active now on unit `u` (0 = A), for a problem's description.
  std::string active(int u) const;
  /// True when a fault is active on unit `u` or cleared less than `grace_s` ago.
  bool recent(int u, double t_s, double grace_s) const;
  uint32_t started() const { return static_cast<uint32_t>(next_); }

 private:
  void apply(int u);

  const std::vector<Fault>& faults_;
  hal::sim::Adis16448Faults* chip_[2];
  size_t next_ = 0;                  ///< first fault not started yet
  std::vector<size_t> active_;       ///< started and not yet cleared
  double last_clear_s_[2] = {-1e300, -1e300};
};

}  // namespace soak
