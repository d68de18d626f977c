#pragma once
// Shock gate: bridges the gyro rates of both IMUs across a mechanical shock
// (thesis §4.1.3, Fig 4.1.6-4.1.8: the hammer hits make the integrated gyro
// azimuths jump). Probe path: float, no heap, no exceptions, every output
// finite for every input (DESIGN.md §3). Shape: Settings -> init -> update ->
// output(), with flags and counters.
//
// Why. A hit rings the arm for ~0.1 s. A MEMS gyro's output during that
// ringing carries a rectified part (vibration rectification) that integrates
// to a net angle step of degrees, which no later measurement of the rate can
// undo: the gyro sources, the SLF rates and the SL-KF's process all carry it.
// The arm's own rotation changes little in 0.1 s (the rig turns at tens of
// deg/s with angular accelerations of tens of deg/s^2: < 0.1 deg of rate
// change, < 0.01 deg of angle, over the gate), so the rate just before the
// hit is a far better estimate of the rate during it than the gyro.
//
// What it does, per tick, before the orientation sources:
//   trip   = any present unit with | |f| - 1 g | > trip_g or an
//            accelerometer axis at saturation_g (the 18 g range): the
//            accelerometer sees the hit (both IMUs are one rigid body, so
//            a trip on either gates both: the far unit's accelerometer sees a
//            small hit less, its gyro not much less).
//   gate   = from a trip until hold_s after the last tripping tick: every
//            present unit's gyro rate is replaced by the straight line
//            fitted (least squares) to its pre_ticks rates before the gate
//            opened, continued for at most extrapolate_max_s and held after
//            that (kShockGateBridging). Default: extrapolate_max_s = 0, the
//            window's mean held. A slope would follow the rig's angular
//            acceleration (~10 deg/s^2: a held rate is ~0.2 deg off per
//            0.2 s gate), but hits 0.4 s apart leave the previous hit's
//            ringing in the window, and its slope is noise: on case1 the
//            three hits then stepped the gyro azimuths by +3.3..+4.2 deg,
//            against -0.6..-0.8 deg with the mean (raw rates: -3.3..-4.4).
//   expiry = a gate open longer than max_gate_s passes the raw rates again
//            (kShockGateExpired) until the accelerometers are quiet for
//            hold_s: continuous vibration must not freeze the gyro.
//   bridge correction (correct_bridge, mine, not the thesis's) = a held rate
//            is wrong by the rig's angular acceleration times the time held.
//            On case1 the hits come while the rig turns faster (body z rate
//            -5 -> -15 deg/s over the 1.2 s of the three hits), and each
//            gate holds ~0.4 s (45 g of ringing decays at 48 Hz, zeta 0.04:
//            0.37 s above trip_g): the held rates left the gyro azimuths
//            0.75 deg RMS off and tilted the gyro-carried gravity by 0.6 deg
//            (~1.5 deg of magnetometer azimuth at the 73 deg dip). So after
//            a gate closes, the mean r1 of the next pre_ticks quiet rates and
//            the held rate r0 give the straight line the true rate most
//            likely followed; the rate held tick k missed, (r1 - r0) (k + c0)
//            / (k1 + c0) (k1: the post window's middle, c0: ticks from r0 to
//            the first held tick), is summed in the body axes of the current
//            tick (each later tick's rotation carries the sum along: A <- (I
//            - [theta]x) A + (k + c0) dt I, a 3x3 per unit) and handed over
//            once as ImuInput::turn_deg, which the gyro-carried states
//            (attitude, gravity, field) add before that tick's rate
//            (kShockGateCorrected). Ticks passed raw after expiry missed
//            nothing and add no weight.
//            A hit before the post window is complete (case1: hits 0.4 s
//            apart leave 1-2 quiet ticks) ends the bridge with r1 over the m
//            quiet ticks there are, and the new gate holds that same mean
//            (c0 = (m + 1) / 2): the older history is from before the last
//            hit, 0.4 s stale. A unit invalid meanwhile, or a turn above
//            max_correction_deg, drops the correction
//            (kShockGateCorrectionDropped: the held error then stays, as
//            without it). Only for extrapolate_max_s = 0 (a held rate).
//            case1, seeds 9001-9005: SLF 0.194 -> 0.121 deg RMS, max 1.12 ->
//            0.86 deg; gyro_a 0.76 -> 0.24 deg RMS with the rectified step
//            switched off in probe-sim (0.08 deg with raw rates and no gate).
// Choices: the trip is on the accelerometer, not the gyro (a fast but real
// rotation is not a shock); the held rate is the unit's own (the two gyros'
// biases differ); accelerations, magnetometers and temperatures pass
// unchanged (the sources have their own gates for those).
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
    float dt_s = 1.0f / 204.8f;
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
  // Bridge correction (see the header comment): A per unit (row-major 3x3,
  // deg per deg/s of r1 - r0, divided by k1 at the end), whether the unit
  // can still be corrected, and where the correction is.
  enum class Bridge : uint8_t { kIdle, kHeld, kPost };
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
