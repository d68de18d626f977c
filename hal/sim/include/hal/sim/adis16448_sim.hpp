#pragma once
// Register-level model of one ADIS16448 on a simulated SPI bus.
//
// Protocol (shared/reference/adis16448.md): 16-bit frames, the reply to a read
// arrives on the next frame; writes are by byte (low byte at addr, high at
// addr+1); a burst is command 0x3E00 with CS held, returning DIAG_STAT, the 11
// data words XGYRO_OUT..TEMP_OUT and, with MSC_CTRL[4], the CRC-16.
// The chip samples internally at 819.2 Hz from power-on; SMPL_PRD's D sets the
// output (and data-ready) rate 819.2/2^D; outputs update on internal ticks
// whose count is a multiple of 2^D, so with D = 2 and power-on at
// -1.25 s (1024 ticks before 0) samples land on k/204.8 s exactly.
// GLOB_CMD[7] resets (registers to defaults, busy for 90 ms), MSC_CTRL[10]
// runs the self-test (45 ms, then DIAG_STAT shows the result).
//
// It checks the driver: SCLK above 1 MHz in a burst or 2 MHz otherwise, a
// stall shorter than timing::kStallUs between chip-select assertions, and any
// access while in reset or during start-up are counted as violations, so a
// driver bug fails a test. A backdoor injects faults.
//
// Probe-path rules apply (it runs inside the Cortex-M4 image): no heap, no
// exceptions, deterministic.
#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/sim/clock.hpp"
#include "hal/sim/sample.hpp"
#include "hal/spi.hpp"
#include "hal/status.hpp"

namespace hal::sim {

/// Faults a test can inject. Counts are "next N occurrences"; flags persist
/// until cleared.
struct Adis16448Faults {
  uint32_t corrupt_next_bursts = 0;  ///< flip one data bit in the next N bursts (CRC then fails)
  uint32_t bad_crc_next_bursts = 0;  ///< send a wrong CRC word in the next N bursts
  uint32_t corrupt_next_frames = 0;  ///< flip one bit of MISO in the next N register frames
  bool stuck = false;                ///< output registers freeze (data-ready keeps toggling)
  bool dead = false;                 ///< no answer at all: MISO reads `dead_miso`, no data-ready
  uint16_t dead_miso = 0x0000;
  bool no_data_ready = false;        ///< chip runs but the data-ready line never rises
  uint16_t force_diag = 0;           ///< bits ORed into DIAG_STAT (persist while set)
  uint16_t prod_id = 0x4040;         ///< value PROD_ID reads (wrong part / wrong chip)
  bool self_test_fails = false;      ///< the next self-test reports gyro+accel failures
};

/// Driver protocol violations the chip detected.
struct Adis16448Violations {
  uint32_t sclk_too_fast = 0;
  uint32_t stall_too_short = 0;
  uint32_t access_in_reset = 0;   ///< any frame while RST held, in reset recovery or power-on
  uint32_t bad_burst_length = 0;  ///< a held-CS transfer that is not a burst command
  uint32_t total() const { return sclk_too_fast + stall_too_short + access_in_reset + bad_burst_length; }
};

struct Adis16448SimSettings {
  int64_t power_on_ns = -1'250'000'000;  ///< power-on instant on the clock timebase
  int64_t phase_ns = 0;                  ///< offset of this unit's internal sample clock
  int32_t clock_error_ppm = 0;           ///< drift of this unit's sample clock
  uint16_t serial_num = 0x0001;
  uint16_t lot_id1 = 0x1824;             ///< a lot with burst CRC support (PX4's check)
  uint16_t lot_id2 = 0x0000;
};

class Adis16448Sim {
 public:
  Adis16448Sim(SampleSource& source, const Adis16448SimSettings& settings = {});

  /// Bus side: one chip-select assertion's worth of words (or, without
  /// hold_cs, one assertion per word), starting at `t_ns`. Fills `miso`.
  void on_transfer(const hal::SpiTransfer& t, int64_t t_ns);

  /// Reset line (active = held in reset). Releasing starts reset recovery.
  void set_reset(bool active, int64_t t_ns);

  /// Time of the first data-ready rising edge strictly after `t_ns`, or a
  /// negative value if there is none (dead, data-ready disabled or stopped,
  /// or the sample source is exhausted: see `exhausted()`).
  int64_t next_data_ready_after(int64_t t_ns);
  /// True once the sample source has returned false.
  bool exhausted() const { return exhausted_; }

  Adis16448Faults& faults() { return faults_; }
  const Adis16448Violations& violations() const { return violations_; }
  /// Register value as the chip holds it now (test backdoor, no bus traffic).
  uint16_t peek(uint8_t addr) const;
  /// Number of output samples produced since power-on (all resets included).
  uint32_t samples_produced() const { return samples_produced_; }

 private:
  // Implementation state: register file, pending read, timing, sample clock.
  void advance_to(int64_t t_ns);
  void handle_frame(uint16_t mosi, uint16_t& miso, int64_t t_ns);
  void handle_burst(const hal::SpiTransfer& t, int64_t t_ns);
  void load_defaults();
  void update_outputs(int64_t t_sample_ns);

  SampleSource& source_;
  Adis16448SimSettings settings_;
  Adis16448Faults faults_{};
  Adis16448Violations violations_{};
  std::array<uint16_t, 0x5A / 2> regs_{};
  uint16_t pending_miso_ = 0;       ///< shifted out on the next frame
  int64_t last_cs_release_ns_ = INT64_MIN / 2;
  int64_t busy_until_ns_ = 0;       ///< reset recovery / power-on / self-test end
  int64_t self_test_done_ns_ = -1;
  bool in_reset_ = false;
  bool exhausted_ = false;
  int64_t last_tick_ns_ = 0;        ///< last internal-sample instant processed
  int64_t tick_index_ = 0;          ///< internal 819.2 Hz tick count since power-on
  uint32_t samples_produced_ = 0;
  uint32_t rng_ = 0x12345678u;      ///< deterministic fault bit choice
};

/// A simulated SPI bus: devices attach at a chip select; every transfer takes
/// bus time (16 bits per word at clock_hz, plus the stall) on the SimClock.
class SimSpiBus {
 public:
  static constexpr size_t kMaxDevices = 4;
  explicit SimSpiBus(SimClock& clock);
  /// Attach a chip at `cs` (nullptr detaches: reads then return 0xFFFF... see .cpp).
  void attach(uint8_t cs, Adis16448Sim* chip);
  /// The hal::SpiDevice the driver uses for chip select `cs`.
  hal::SpiDevice& device(uint8_t cs);

 private:
  class Device final : public hal::SpiDevice {
   public:
    Status transfer(const hal::SpiTransfer& t) override;
    uint8_t chip_select() const override { return cs_; }
    SimSpiBus* bus_ = nullptr;
    uint8_t cs_ = 0;
  };
  SimClock& clock_;
  std::array<Adis16448Sim*, kMaxDevices> chips_{};
  std::array<Device, kMaxDevices> devices_{};
};

}  // namespace hal::sim
