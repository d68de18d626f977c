#pragma once
// ADIS16448 driver: bring-up, configuration, self-test, burst read with CRC,
// health. It sees only hal:: interfaces (SPI device, clock, reset line), so the
// same code runs on the board, on the MCU and against the simulated chip.
//
// Non-blocking state machine after PX4's (adis16448.md §7):
//   kPowerOn → kResetPulse → kResetRecovery → kCheckId → kSelfTest →
//   kConfigure → kRunning, with kFailed after repeated failure.
// Every wait has a named duration from registers.hpp and every step a 1 s
// deadline; `service()` never blocks for longer than a few SPI frames, so one
// unit recovering never stalls the 204.8 Hz loop that serves the other.
//
// Health: counters per failure class that are never decremented, and a leaky
// failure counter (+1 per failure, −1 per good sample) that forces
// re-initialisation above `Settings::failure_threshold`. A unit whose bring-up
// fails `max_bringup_attempts` times in a row is marked kFailed (an event the
// firmware reports) and retried every `failed_retry_us`.
#include <cstddef>
#include <cstdint>

#include "adis16448/registers.hpp"
#include "hal/clock.hpp"
#include "hal/gpio.hpp"
#include "hal/spi.hpp"

namespace adis16448 {

/// One converted burst. Axes are the sensor's own.
struct Sample {
  int64_t t_ns = 0;            ///< when it was read (the caller's data-ready edge)
  float gyro_dps[3] = {};
  float accel_g[3] = {};
  float mag_mgauss[3] = {};
  float baro_mbar = 0.0f;
  float temp_c = 0.0f;
  uint16_t diag_stat = 0;      ///< raw DIAG_STAT of this burst
};

/// Raw burst words XGYRO_OUT..TEMP_OUT and their conversion (exposed for tests
/// and for tools that decode traces).
void convert_burst(const uint16_t (&data)[burst::kDataWords], Sample& out);

/// DIAG_STAT decoded to words ("z-accel self-test, spi failure"), written into
/// `buf` (always terminated, cut short if it does not fit). Returns `buf`.
const char* describe_diag(uint16_t diag_stat, char* buf, size_t cap);

enum class State : uint8_t {
  kIdle,           ///< not started
  kPowerOn,        ///< waiting timing::kPowerOnUs after power was applied
  kResetPulse,     ///< RST held low for timing::kResetPulseUs
  kResetRecovery,  ///< waiting timing::kResetRecoveryUs
  kCheckId,        ///< reading PROD_ID
  kSelfTest,       ///< MSC_CTRL[10] self-test running (timing::kSelfTestUs)
  kConfigure,      ///< writing and verifying the configuration table
  kRunning,        ///< burst reads
  kFailed,         ///< gave up; retried every Settings::failed_retry_us
};
const char* to_string(State s);

/// Counters per failure class (never decremented; they travel in telemetry).
struct Counters {
  uint32_t samples_ok = 0;
  uint32_t crc_errors = 0;          ///< burst CRC mismatch: sample dropped
  uint32_t bus_errors = 0;          ///< SPI transfer failed: sample dropped
  uint32_t spi_failures = 0;        ///< DIAG_STAT[3] set: sample dropped
  uint32_t diag_errors = 0;         ///< other DIAG_STAT error bits: sample kept, flagged
  uint32_t drdy_timeouts = 0;       ///< data-ready watchdog fired
  uint32_t repeated_samples = 0;    ///< burst identical to the previous one
  uint32_t stuck_events = 0;        ///< a channel frozen for Settings::stuck_samples
  uint32_t withheld_samples = 0;    ///< frozen-looking or not yet moving again: not delivered
  uint32_t config_mismatches = 0;   ///< round-robin check found a register changed
  uint32_t prod_id_mismatches = 0;
  uint32_t self_test_failures = 0;
  uint32_t bringup_failures = 0;    ///< any bring-up attempt that did not reach kRunning
  uint32_t reinits = 0;             ///< re-initialisations forced while running
  uint32_t unit_failures = 0;       ///< transitions to kFailed
  uint32_t recoveries = 0;          ///< kFailed → kRunning
};

/// What a read gave.
enum class ReadResult : uint8_t {
  kOk,          ///< sample valid
  kDiagError,   ///< sample valid but DIAG_STAT reports an error (flagged, counted)
  kCrcError,    ///< dropped
  kBusError,    ///< dropped
  kSpiFailure,  ///< DIAG_STAT[3]: dropped
  kNotRunning,  ///< unit is bringing up, recovering or failed
  kFrozen,      ///< a channel has held one value too long, or a stuck unit's samples have not moved yet: withheld
};

/// Events for the firmware to report (one pending at a time, latest wins
/// except that kFailed is never overwritten by a lesser event).
enum class Event : uint8_t { kNone, kUp, kReinit, kFailed, kRecovered };

struct Settings {
  uint32_t register_sclk_hz = timing::kMaxSclkHz;    ///< ≤ 2 MHz (adis16448.md §4)
  uint32_t burst_sclk_hz = timing::kMaxBurstSclkHz;  ///< ≤ 1 MHz in bursts
  uint32_t stall_us = timing::kStallUs;              ///< between frames
  uint8_t decimation = 2;         ///< SMPL_PRD D: 819.2/2^D → 204.8 Hz
  uint8_t filter_log2_taps = 2;   ///< SENS_AVG B: 4-tap Bartlett at 819.2 Hz
  bool self_test = true;          ///< run MSC_CTRL[10] at bring-up
  bool require_crc = true;        ///< MSC_CTRL[4]; early AMLZ parts lack it (set false)
  uint8_t failure_threshold = 10; ///< leaky counter limit (PX4)
  uint8_t max_bringup_attempts = 3;
  uint32_t failed_retry_us = 5'000'000;  ///< the first retry of a failed unit
  uint16_t config_check_every = 20;  ///< samples between register checks (~100 ms)
  /// Frozen output. A gyro or accelerometer channel's noise is ~3 LSB
  /// (datasheet noise densities at 204.8 Hz), so it repeats a value with
  /// p < 0.1: a channel holding one value (away from its range limit, where
  /// a clipped reading is legitimately constant) for frozen_samples bursts
  /// has its samples withheld, for stuck_samples the unit is stuck and
  /// re-initialised. A stuck unit rejoins only once every channel has moved
  /// for moving_samples bursts in a row. The checks start once every channel
  /// has moved since bring-up. 0 turns them off.
  uint16_t frozen_samples = 12;      ///< 59 ms
  uint16_t stuck_samples = 41;       ///< 0.2 s
  uint16_t moving_samples = 20;
  /// A failed unit is retried after failed_retry_us, doubling with each
  /// failure in a row up to failed_retry_max_us.
  uint32_t failed_retry_max_us = 80'000'000;
  uint8_t drdy_timeouts_to_reinit = 8;
  uint32_t step_deadline_us = 1'000'000;  ///< every bring-up wait (PX4's 1 s)
};

/// Sticky flags describing the unit now.
struct Flags {
  bool running = false;
  bool failed = false;
  bool diag_error = false;      ///< last sample had DIAG_STAT error bits
  bool mag_baro_selftest_failed = false;  ///< logged, not blocking (PX4)
  bool stuck = false;
};

class Adis16448 {
 public:
  /// `reset_line` may be null: software reset (GLOB_CMD[7]) is used instead.
  Adis16448(hal::SpiDevice& spi, hal::Clock& clock, hal::OutputLine* reset_line,
            const Settings& settings = {});

  /// Begin bring-up. `powered_for_us` says how long power has been on
  /// already (0 = just applied: wait the full timing::kPowerOnUs).
  void start(uint32_t powered_for_us = 0);
  /// Advance bring-up, recovery and retries. Non-blocking; call every tick.
  void service();
  /// Burst-read one sample (only in kRunning). `t_ns` is stamped on it.
  ReadResult read(Sample& out, int64_t t_ns);
  /// The caller's data-ready watchdog fired for this unit.
  void note_drdy_timeout();

  State state() const { return state_; }
  bool running() const { return state_ == State::kRunning; }
  const Counters& counters() const { return counters_; }
  Flags flags() const;
  /// Pop the pending event (kNone if none).
  Event take_event();
  /// The last failure, one line ("PROD_ID 0x0000, expected 0x4040: no answer").
  const char* last_error() const { return last_error_; }
  /// The configuration table: {register, bits that must be set, bits that
  /// must be clear}. Written at bring-up, read back, and one entry re-checked
  /// every Settings::config_check_every samples.
  struct ConfigEntry {
    uint8_t reg;
    uint16_t set;
    uint16_t clear;
  };
  static constexpr int kConfigEntries = 3;
  const ConfigEntry* config_table() const { return config_; }

 private:
  void enter(State s, uint32_t wait_us);
  void fail_bringup(const char* why);
  void fail_running(const char* why);
  void retry_or_fail(const char* why);
  void post(Event e);
  bool read_register(uint8_t addr, uint16_t& value, bool twice = true);
  bool write_register(uint8_t addr, uint16_t value);
  bool write_byte(uint8_t addr, uint8_t value);
  void step_check_id();
  void step_self_test();
  void step_configure();
  bool check_config_entry(int index);
  void note_failure();
  enum class FrozenCheck : uint8_t { kOk, kWithhold, kStuck };
  /// The per-channel frozen-output test of this burst (before prev_words_ moves on).
  FrozenCheck check_frozen(const uint16_t (&data)[burst::kDataWords]);
  void set_error(const char* prefix, uint16_t got, uint16_t want, const char* suffix);

  hal::SpiDevice& spi_;
  hal::Clock& clock_;
  hal::OutputLine* reset_line_;
  Settings settings_;
  ConfigEntry config_[kConfigEntries];

  State state_ = State::kIdle;
  int64_t wait_until_ns_ = 0;      ///< earliest time for the next step
  int64_t deadline_ns_ = 0;        ///< step must complete by then
  bool self_test_started_ = false;
  uint8_t bringup_attempts_ = 0;
  bool was_failed_ = false;
  bool was_up_ = false;
  uint8_t leaky_failures_ = 0;
  uint8_t drdy_misses_in_row_ = 0;
  uint16_t samples_since_check_ = 0;
  int next_check_ = 0;
  uint16_t prev_words_[burst::kDataWords] = {};
  bool have_prev_ = false;
  uint16_t identical_in_row_ = 0;   ///< whole bursts identical (the repeated_samples counter)
  static constexpr int kInertialChannels = 6;  ///< gyro x y z, accel x y z
  uint16_t channel_same_[kInertialChannels] = {};  ///< bursts each channel has held its value
  uint16_t moving_in_row_ = 0;                      ///< bursts with every channel moving (stuck unit rejoining)
  uint8_t moved_channels_ = 0;                      ///< bit per channel that has changed since power-on (kept through re-initialisations)
  uint8_t failures_in_row_ = 0;                     ///< kFailed entries without a good run between: the backoff
  uint32_t good_since_up_ = 0;
  bool diag_error_ = false;
  bool stuck_ = false;
  bool mag_baro_selftest_failed_ = false;
  Event event_ = Event::kNone;
  Counters counters_{};
  char last_error_[192] = "";
};

}  // namespace adis16448
