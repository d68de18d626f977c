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

/// Bus time of one chip-select assertion carrying `words` 16-bit words at
/// `clock_hz`, rounded up to whole nanoseconds (0 for a zero clock). The bus
/// and the chip both use it, so the chip's stall check sees the bus's timing.
constexpr int64_t spi_assertion_ns(size_t words, uint32_t clock_hz) {
  if (clock_hz == 0) return 0;
  const int64_t bits_ns = static_cast<int64_t>(words) * 16 * 1'000'000'000;
  return (bits_ns + static_cast<int64_t>(clock_hz) - 1) / static_cast<int64_t>(clock_hz);
}

/// Total bus time of a transfer: every assertion (one for `hold_cs`, else one
/// per word) followed by `stall_us` with chip select high.
constexpr int64_t spi_transfer_ns(const hal::SpiTransfer& t) {
  const int64_t stall_ns = static_cast<int64_t>(t.stall_us) * 1000;
  if (t.hold_cs) return spi_assertion_ns(t.words, t.clock_hz) + stall_ns;
  return static_cast<int64_t>(t.words) * (spi_assertion_ns(1, t.clock_hz) + stall_ns);
}

class Adis16448Sim {
 public:
  /// Returned by next_data_ready_after when no edge will come. Edge times
  /// themselves may be negative (the default power-on is at -1.25 s), so
  /// compare with this value, not with 0 (hal/sim/README.md).
  static constexpr int64_t kNoEdge = INT64_MIN;

  Adis16448Sim(SampleSource& source, const Adis16448SimSettings& settings = {});

  /// Bus side: one chip-select assertion's worth of words (or, without
  /// hold_cs, one assertion per word), starting at `t_ns`. Fills `miso`.
  /// Without hold_cs, word i's assertion starts at
  /// t_ns + i * (spi_assertion_ns(1, clock_hz) + stall_us * 1000), as SimSpiBus
  /// clocks it. `mosi` and `miso` may be the same buffer.
  void on_transfer(const hal::SpiTransfer& t, int64_t t_ns);

  /// Reset line (active = held in reset). Releasing starts reset recovery.
  void set_reset(bool active, int64_t t_ns);

  /// Time of the first data-ready rising edge strictly after `t_ns`, or
  /// kNoEdge (a negative value) if there is none (dead, data-ready disabled
  /// or stopped, or the sample source is exhausted: see `exhausted()`).
  /// Asking fetches that sample from the source (so exhaustion is known now);
  /// it is delivered into the registers at its instant.
  int64_t next_data_ready_after(int64_t t_ns);
  /// Bring the chip's state up to `t_ns`: every output sample at or before it
  /// lands in the registers (the other entry points do this themselves;
  /// SimDataReady calls it at each edge so `peek` shows that edge's sample).
  void advance(int64_t t_ns) { advance_to(t_ns); }
  /// True once the sample source has returned false.
  bool exhausted() const { return exhausted_; }

  Adis16448Faults& faults() { return faults_; }
  const Adis16448Violations& violations() const { return violations_; }
  /// Register value as the chip holds it now (test backdoor, no bus traffic,
  /// no clear-on-read). State is as of the chip's last touch: peek does not
  /// advance the chip's time.
  uint16_t peek(uint8_t addr) const;
  /// Number of output samples produced since power-on (all resets included).
  uint32_t samples_produced() const { return samples_produced_; }

 private:
  // Sample clock: internal tick k is at tick_base_ns_ + floor(k * tick_num_ / tick_den_).
  int64_t tick_time_ns(int64_t tick) const;
  int64_t first_tick_at_or_after(int64_t t_ns) const;
  unsigned decimation() const;
  bool internal_clock() const;
  bool find_next_sample(int64_t& tick) const;
  void drop_prefetch();
  void advance_to(int64_t t_ns);
  void apply_sample(const PhysicalSample& s);
  void finish_self_test();
  // Bus side.
  bool busy_at(int64_t t_ns) const;
  void begin_assertion(int64_t start_ns, int64_t duration_ns, uint32_t clock_hz, uint32_t max_hz);
  void handle_frame(uint16_t mosi, uint16_t& miso, int64_t t_ns, uint32_t clock_hz);
  void handle_burst(const hal::SpiTransfer& t, int64_t t_ns);
  uint16_t read_register(uint8_t addr);
  void write_byte(uint8_t addr, uint8_t value, int64_t t_ns);
  void software_reset(int64_t t_ns);
  void load_defaults();
  uint32_t next_random();

  SampleSource& source_;
  Adis16448SimSettings settings_;
  Adis16448Faults faults_{};
  Adis16448Violations violations_{};
  std::array<uint16_t, 0x5A / 2> regs_{};  ///< DIAG_STAT slot holds the latched bits
  uint16_t pending_miso_ = 0;              ///< shifted out on the next frame
  int64_t last_cs_release_ns_ = INT64_MIN / 2;
  int64_t busy_until_ns_ = 0;              ///< end of power-on / reset recovery
  bool self_test_running_ = false;
  int64_t self_test_done_ns_ = 0;          ///< valid while self_test_running_
  bool in_reset_ = false;                  ///< RST held active
  bool exhausted_ = false;
  int64_t tick_base_ns_ = 0;               ///< time of internal tick 0
  int64_t tick_num_ = 1;                   ///< tick period = tick_num_ / tick_den_ ns
  int64_t tick_den_ = 1;
  int64_t next_tick_ = 0;                  ///< first internal tick not yet processed
  bool prefetched_ = false;                ///< prefetch_ holds the sample of prefetch_tick_
  int64_t prefetch_tick_ = 0;
  PhysicalSample prefetch_{};
  uint32_t samples_produced_ = 0;
  uint32_t rng_ = 0x12345678u;             ///< deterministic fault bit choice
};

/// A simulated SPI bus: devices attach at a chip select; every transfer takes
/// bus time (16 bits per word at clock_hz, plus the stall) on the SimClock.
class SimSpiBus {
 public:
  static constexpr size_t kMaxDevices = 4;
  explicit SimSpiBus(SimClock& clock);
  // Devices point back at the bus: it must not be copied or moved.
  SimSpiBus(const SimSpiBus&) = delete;
  SimSpiBus& operator=(const SimSpiBus&) = delete;
  /// Attach a chip at `cs` (nullptr detaches: an empty chip select reads
  /// 0x0000 and the transfer still takes bus time). cs >= kMaxDevices is ignored.
  void attach(uint8_t cs, Adis16448Sim* chip);
  /// The hal::SpiDevice the driver uses for chip select `cs`. For
  /// cs >= kMaxDevices it returns a device whose transfers fail with
  /// kInvalidArgument.
  hal::SpiDevice& device(uint8_t cs);

 private:
  class Device final : public hal::SpiDevice {
   public:
    Status transfer(const hal::SpiTransfer& t) override;
    uint8_t chip_select() const override { return cs_; }
    SimSpiBus* bus_ = nullptr;
    uint8_t cs_ = 0;
  };
  Status run(uint8_t cs, const hal::SpiTransfer& t);
  SimClock& clock_;
  std::array<Adis16448Sim*, kMaxDevices> chips_{};
  std::array<Device, kMaxDevices> devices_{};
  Device invalid_{};  ///< returned for an out-of-range chip select
};

}  // namespace hal::sim
