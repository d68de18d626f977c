#pragma once
// Test rig for hal/sim: one simulated ADIS16448 on chip select 0, driven by
// hand-written frame sequences through hal::SpiDevice (no driver involved).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "adis16448/registers.hpp"
#include "hal/sim/adis16448_sim.hpp"
#include "hal/sim/clock.hpp"
#include "hal/sim/lines.hpp"
#include "hal/sim/sample.hpp"

namespace simtest {

using hal::Status;
using hal::sim::Adis16448Sim;
using hal::sim::Adis16448SimSettings;
using hal::sim::PhysicalSample;
namespace reg = adis16448::reg;
namespace cmd = adis16448::cmd;

inline constexpr int64_t kPowerOnNs = -1'250'000'000;
inline constexpr int64_t kMs = 1'000'000;
inline constexpr int64_t kUs = 1'000;

/// A source the test controls: a fixed value, a limit, and a log of instants.
class ScriptSource final : public hal::sim::SampleSource {
 public:
  bool sample_at(int64_t t_ns, PhysicalSample& out) override {
    times.push_back(t_ns);
    if (t_ns >= end_ns) return false;
    out = value;
    return true;
  }
  PhysicalSample value{};
  int64_t end_ns = INT64_MAX;  ///< first instant with no data
  std::vector<int64_t> times;  ///< every instant the chip asked for
};

class Rig {
 public:
  explicit Rig(const Adis16448SimSettings& s = {})
      : power_on_(s.power_on_ns), clock(s.power_on_ns), chip(source, s), bus(clock), dr(clock, chip), rst(clock, chip) {
    bus.attach(0, &chip);
  }
  hal::SpiDevice& dev() { return bus.device(0); }
  /// Let power-on start-up (205 ms) pass.
  void boot() { clock.advance_to(settings_power_on() + 205 * kMs); }
  int64_t settings_power_on() const { return power_on_; }

  /// Separate frames (CS toggled per word) at `hz` with `stall_us`.
  std::vector<uint16_t> frames(std::initializer_list<uint16_t> mosi, uint32_t hz = 1'000'000,
                               uint32_t stall_us = 40) {
    std::vector<uint16_t> out(mosi);
    std::vector<uint16_t> in(mosi.size(), 0xDEAD);
    hal::SpiTransfer t;
    t.mosi = out.data();
    t.miso = in.data();
    t.words = out.size();
    t.clock_hz = hz;
    t.stall_us = stall_us;
    EXPECT_EQ(dev().transfer(t), Status::kOk);
    return in;
  }
  /// Register read by frames: command, then a dummy frame carrying the answer.
  uint16_t read(uint8_t addr) { return frames({cmd::read(addr), 0x0000})[1]; }
  /// 16-bit write as two byte writes, low byte first.
  void write16(uint8_t addr, uint16_t v) {
    frames({cmd::write(addr, static_cast<uint8_t>(v & 0xFF)),
            cmd::write(static_cast<uint8_t>(addr + 1), static_cast<uint8_t>(v >> 8))});
  }
  /// Held-CS transfer of `words` words starting with `first` (0x3E00 = burst).
  std::vector<uint16_t> held(size_t words, uint16_t first = cmd::kBurst, uint32_t hz = 1'000'000,
                             uint32_t stall_us = 40) {
    std::vector<uint16_t> out(words, 0x0000);
    out[0] = first;
    std::vector<uint16_t> in(words, 0xDEAD);
    hal::SpiTransfer t;
    t.mosi = out.data();
    t.miso = in.data();
    t.words = words;
    t.clock_hz = hz;
    t.stall_us = stall_us;
    t.hold_cs = true;
    EXPECT_EQ(dev().transfer(t), Status::kOk);
    return in;
  }
  std::vector<uint16_t> burst() { return held(adis16448::burst::kWords); }
  /// Wait for the next data-ready edge (must come within a second).
  int64_t edge() {
    int64_t t = 0;
    EXPECT_EQ(dr.wait_edge(1'000'000, t), Status::kOk);
    return t;
  }

  int64_t power_on_;
  ScriptSource source;
  hal::sim::SimClock clock;
  Adis16448Sim chip;
  hal::sim::SimSpiBus bus;
  hal::sim::SimDataReady dr;
  hal::sim::SimResetLine rst;
};

/// Internal tick k of a chip powered on at `base` with no clock error:
/// base + floor(k / 819.2 s) in ns = base + floor(k * 9765625 / 8).
inline int64_t tick_ns(int64_t base, int64_t k) { return base + k * 9'765'625 / 8; }

}  // namespace simtest
