#pragma once
// Shock gate: bridges the gyro rates of both IMUs across a mechanical shock
// (thesis §4.1.3, Fig 4.1.6-4.1.8: the hammer hits make the integrated gyro
// azimuths jump). Probe path: float, no heap, no exceptions, every output
// finite for every input (DESIGN.md §3). Shape: Settings -> init -> update ->
// output(), with flags and counters.
//
// Per tick, before the orientation sources, update(a, b) rewrites the gyro
// rates in place: a trip (either unit's | |f| - 1 g | > trip_g, or an axis at
// saturation_g) opens the gate on both units until hold_s after the last
// trip; meanwhile each unit's rate is its own mean of the pre_ticks rates
// before the gate (a fitted line with extrapolate_max_s > 0;
// kShockGateBridging). A gate open longer than max_gate_s
// passes raw rates again (kShockGateExpired). With correct_bridge, once the
// gate closes, the rate the held ticks missed comes back once as
// ImuInput::turn_deg (kShockGateCorrected), which the gyro-carried states add.
// Accelerations, magnetometers and temperatures pass unchanged. Why, and the
// bridge correction's derivation: fusion/README.md "Shock gate
// (shock_gate.hpp)".
#include <array>
#include <cstdint>

#include "fusion/orientation.hpp"

namespace fusion {

// ShockGateOutput::flags bits.
inline constexpr uint32_t kShockGateTripped = 1u << 0;   ///< an accelerometer tripped this tick
inline constexpr uint32_t kShockGateBridging = 1u << 1;  ///< gyro rates replaced by the pre-shock rates
inline constexpr uint32_t kShockGateExpired = 1u << 2;   ///< gate open longer than max_gate_s: raw rates
inline constexpr uint32_t kShockGateNoHistory = 1u << 3; ///< gate opened before pre_ticks of history: raw rates
inline constexpr uint32_t kShockGateCorrected = 1u << 4;  ///< this tick hands over the bridge correction (ImuInput::turn_deg)
inline constexpr uint32_t kShockGateCorrectionDropped = 1u << 5;  ///< a pending correction was dropped this tick

struct ShockGateOutput {
  uint32_t flags = 0;
  float excess_g = 0.0f;  ///< max over the units of | |f| - 1 g | this tick
  uint64_t trips = 0;     ///< gates opened since init
  uint64_t bridged_ticks = 0;
  uint64_t corrections = 0;          ///< bridge corrections handed over (per unit)
  uint64_t corrections_dropped = 0;  ///< pending corrections dropped (per unit)
  float last_correction_deg = 0.0f;  ///< |turn| of the last correction handed over, largest unit
};

class ShockGate {
 public:
  struct Settings {
    bool enabled = true;
    float trip_g = 0.5f;         ///< | |f| - 1 g | above: a shock (rig motion: < 0.1 g)
    float saturation_g = 17.5f;  ///< an axis at or above: a shock (ADIS16448: +-18 g)
    float hold_s = 0.12f;        ///< the gate stays open this long after the last trip
    float max_gate_s = 1.0f;     ///< longer than this: raw rates again (kShockGateExpired)
    uint32_t pre_ticks = 16;     ///< ticks the bridging line is fitted to (2..kMaxPre): 78 ms
    float extrapolate_max_s = 0.0f;  ///< the line's slope is used this long, the rate held after
    bool correct_bridge = true;      ///< hand over the bridge correction (needs extrapolate_max_s = 0)
    float max_correction_deg = 10.0f;  ///< a larger correction is dropped as implausible
    float dt_s = kTickDt_s_f;
  };
  static constexpr uint32_t kMaxPre = 16;
  static constexpr std::size_t kUnits = 2;

  /// Out-of-range settings are replaced by the defaults; returns false then.
  bool init(const Settings& s);
  /// Gates the gyro rates of a and b in place (invalid units are left alone).
  void update(ImuInput& a, ImuInput& b);
  const ShockGateOutput& output() const { return out_; }
  const Settings& settings() const { return s_; }

 private:
  Settings s_{};
  ShockGateOutput out_{};
  // Ring of the last rates per unit (before any gating) for the held rate.
  std::array<std::array<std::array<float, 3>, kMaxPre>, kUnits> ring_{};
  std::array<uint32_t, kUnits> ring_count_{};
  uint32_t ring_head_ = 0;
  std::array<std::array<float, 3>, kUnits> held_{};   ///< the line's rate at the first gated tick
  std::array<std::array<float, 3>, kUnits> slope_{};  ///< its slope, deg/s per tick
  std::array<bool, kUnits> held_ok_{};
  // Bridge correction (fusion/README.md, "Shock gate"): A per unit (row-major 3x3,
  // deg per deg/s of r1 - r0, divided by k1 at the end), whether the unit
  // can still be corrected, and where the correction is.
  enum class Bridge : uint8_t { kIdle, kHeld, kPost };
  // The steps of update(). Inline: called from shock_gate.cpp only, where
  // they are defined, they fold back into update().
  inline uint32_t ticks_of(float t_s) const;  ///< a time in whole ticks (rounded)
         /// out_.excess_g of this tick; true if either unit trips the gate.
         inline bool measure_excess(ImuInput* const in[kUnits]);
  /// The gate opens: the held line of each unit's rate, and the bridge's start.
  inline void open_gate(ImuInput* const in[kUnits]);
  /// The least-squares line through each unit's last pre_ticks rates.
  inline void fit_held_lines();
  /// The gated tick's rates from the held lines (kShockGateBridging).
  inline void hold_rates(ImuInput* const in[kUnits]);
  void bridge_step(ImuInput* const in[kUnits]);
  void bridge_finish(ImuInput* const in[kUnits], uint32_t m);
  void mean_of_last(std::size_t u, uint32_t m, float mean[3]) const;
  std::array<std::array<float, 9>, kUnits> bridge_{};
  std::array<bool, kUnits> bridge_ok_{};
  Bridge bridge_phase_ = Bridge::kIdle;
  uint32_t bridge_k_ = 0;      ///< ticks since the gate opened (0: the first held tick)
  uint32_t bridge_post_ = 0;   ///< quiet ticks since the gate closed
  uint32_t bridge_k_post_ = 0; ///< bridge_k_ of the first quiet tick
  float bridge_c0_ = 0.0f;     ///< ticks from r0's centre to the first held tick
  bool open_ = false;
  bool expired_ = false;
  uint32_t since_trip_ = 0;  ///< ticks since the last tripping tick
  uint32_t open_ticks_ = 0;
};

}  // namespace fusion
