#include "adis16448/adis16448.hpp"

namespace adis16448 {

namespace {

constexpr int64_t kNsPerUs = 1000;
// Self-test finishes in timing::kSelfTestUs; poll MSC_CTRL[10] after a margin.
constexpr uint32_t kSelfTestMarginUs = 5'000;
// A unit that came up counts as healthy again (bring-up attempts forgiven)
// after this many good samples in a row: 10 s at 204.8 Hz.
constexpr uint32_t kGoodSamplesToForgive = 2048;

// Allocation-free text helpers for last_error() (no printf on the probe path:
// newlib's printf family may allocate).
template <size_t N>
void append(char (&buf)[N], const char* s) {
  size_t n = 0;
  while (n < N - 1 && buf[n] != '\0') ++n;
  while (n < N - 1 && *s != '\0') buf[n++] = *s++;
  buf[n] = '\0';
}

template <size_t N>
void append_hex16(char (&buf)[N], uint16_t v) {
  static constexpr char kDigits[] = "0123456789ABCDEF";
  char tmp[7] = {'0', 'x', kDigits[(v >> 12) & 0xF], kDigits[(v >> 8) & 0xF],
                 kDigits[(v >> 4) & 0xF], kDigits[v & 0xF], '\0'};
  append(buf, tmp);
}

const char* reg_name(uint8_t addr) {
  switch (addr) {
    case reg::MSC_CTRL: return "MSC_CTRL";
    case reg::SMPL_PRD: return "SMPL_PRD";
    case reg::SENS_AVG: return "SENS_AVG";
    case reg::PROD_ID: return "PROD_ID";
    case reg::DIAG_STAT: return "DIAG_STAT";
    default: return "register";
  }
}

int16_t as_signed(uint16_t w) { return static_cast<int16_t>(w); }

}  // namespace

const char* describe_diag(uint16_t diag_stat, char* buf, size_t cap) {
  if (buf == nullptr || cap == 0) return buf;
  struct Bit {
    uint16_t mask;
    const char* name;
  };
  // PX4's ADIS16448-specific meanings; bits 12..10 are one group because the
  // peers disagree on their order (adis16448.md §6).
  static constexpr Bit kBits[] = {
      {diag::kZAcclSelfTest, "z-accel self-test"}, {diag::kYAcclSelfTest, "y-accel self-test"},
      {diag::kXAcclSelfTest, "x-accel self-test"}, {diag::kGyroSelfTestMask, "gyro self-test"},
      {diag::kFlashChecksum, "flash checksum"},    {diag::kSelfTestError, "self-test error"},
      {diag::kOverrange, "overrange"},             {diag::kSpiFailure, "spi failure"},
      {diag::kFlashUpdateFail, "flash update"},    {diag::kBaroTest, "baro test"},
      {diag::kMagTest, "mag test"},
  };
  size_t n = 0;
  auto put = [&](const char* s) {
    while (*s != '\0' && n + 1 < cap) buf[n++] = *s++;
  };
  bool any = false;
  for (const Bit& b : kBits) {
    if ((diag_stat & b.mask) == 0) continue;
    if (any) put(", ");
    put(b.name);
    any = true;
  }
  if (!any) put("no error");
  buf[n] = '\0';
  return buf;
}

const char* to_string(State s) {
  switch (s) {
    case State::kIdle: return "idle";
    case State::kPowerOn: return "power-on";
    case State::kResetPulse: return "reset";
    case State::kResetRecovery: return "reset-recovery";
    case State::kCheckId: return "check-id";
    case State::kSelfTest: return "self-test";
    case State::kConfigure: return "configure";
    case State::kRunning: return "running";
    case State::kFailed: return "failed";
  }
  return "unknown";
}

void convert_burst(const uint16_t (&data)[burst::kDataWords], Sample& out) {
  // Data words in burst order: X/Y/ZGYRO, X/Y/ZACCL, X/Y/ZMAGN, BARO, TEMP.
  for (int i = 0; i < 3; ++i) {
    out.gyro_dps[i] = static_cast<float>(as_signed(data[i])) * scale::kGyroDpsPerLsb;
    out.accel_g[i] = static_cast<float>(as_signed(data[3 + i])) * scale::kAcclGPerLsb;
    out.mag_mgauss[i] = static_cast<float>(as_signed(data[6 + i])) * scale::kMagnMgaussPerLsb;
  }
  // BARO_OUT is unsigned (ADI's example 0xC13C = 989 mbar; adis16448.md §2).
  out.baro_mbar = static_cast<float>(data[9]) * scale::kBaroMbarPerLsb;
  // TEMP_OUT: 12-bit two's complement; sign-extend bit 11 whatever the part
  // puts in bits 15:12.
  int32_t t = data[10] & 0x0FFF;
  if (t & 0x0800) t -= 0x1000;
  out.temp_c = scale::kTempOffsetC + static_cast<float>(t) * scale::kTempCPerLsb;
}

Adis16448::Adis16448(hal::SpiDevice& spi, hal::Clock& clock, hal::OutputLine* reset_line,
                     const Settings& settings)
    : spi_(spi), clock_(clock), reset_line_(reset_line), settings_(settings) {
  const uint16_t smpl = smpl_prd::value(settings_.decimation);
  config_[0] = {reg::SMPL_PRD, smpl,
                static_cast<uint16_t>(smpl_prd::kDecimationMask & ~smpl)};
  uint16_t msc_set = msc_ctrl::kDrEnable | msc_ctrl::kDrActiveHigh;
  uint16_t msc_clear = msc_ctrl::kDrDio2 | msc_ctrl::kPercussion | msc_ctrl::kSelfTest |
                       msc_ctrl::kFlashTest;
  if (settings_.require_crc) {
    msc_set = static_cast<uint16_t>(msc_set | msc_ctrl::kBurstCrc);
  } else {
    msc_clear = static_cast<uint16_t>(msc_clear | msc_ctrl::kBurstCrc);
  }
  config_[1] = {reg::MSC_CTRL, msc_set, msc_clear};
  const uint16_t taps = static_cast<uint16_t>(settings_.filter_log2_taps & sens_avg::kFilterMask);
  config_[2] = {reg::SENS_AVG, static_cast<uint16_t>(sens_avg::kRange1000 | taps),
                static_cast<uint16_t>((sens_avg::kRangeMask & ~sens_avg::kRange1000) |
                                      (sens_avg::kFilterMask & ~taps))};
}

void Adis16448::enter(State s, uint32_t wait_us) {
  state_ = s;
  wait_until_ns_ = clock_.now_ns() + static_cast<int64_t>(wait_us) * kNsPerUs;
  deadline_ns_ = wait_until_ns_ + static_cast<int64_t>(settings_.step_deadline_us) * kNsPerUs;
}

void Adis16448::start(uint32_t powered_for_us) {
  bringup_attempts_ = 0;
  const uint32_t wait = powered_for_us >= timing::kPowerOnUs ? 0 : timing::kPowerOnUs - powered_for_us;
  enter(State::kPowerOn, wait);
}

void Adis16448::post(Event e) {
  if (event_ == Event::kFailed && e != Event::kRecovered) return;
  event_ = e;
}

Event Adis16448::take_event() {
  const Event e = event_;
  event_ = Event::kNone;
  return e;
}

Flags Adis16448::flags() const {
  Flags f;
  f.running = state_ == State::kRunning;
  f.failed = state_ == State::kFailed;
  f.diag_error = diag_error_;
  f.mag_baro_selftest_failed = mag_baro_selftest_failed_;
  f.stuck = stuck_;
  return f;
}

void Adis16448::set_error(const char* prefix, uint16_t got, uint16_t want, const char* suffix) {
  last_error_[0] = '\0';
  append(last_error_, prefix);
  append_hex16(last_error_, got);
  if (want != got) {
    append(last_error_, ", expected ");
    append_hex16(last_error_, want);
  }
  append(last_error_, suffix);
}

bool Adis16448::read_register(uint8_t addr, uint16_t& value, bool twice) {
  // The reply arrives one frame late. Configuration registers are read twice
  // and both replies must agree (PX4); DIAG_STAT clears on read, so it is
  // read once (a second read would see the bits already cleared).
  const uint16_t mosi[3] = {cmd::read(addr), twice ? cmd::read(addr) : cmd::read(reg::FLASH_CNT),
                            cmd::read(reg::FLASH_CNT)};
  uint16_t miso[3] = {};
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = twice ? 3 : 2;
  t.clock_hz = settings_.register_sclk_hz;
  t.stall_us = settings_.stall_us;
  t.hold_cs = false;
  if (spi_.transfer(t) != hal::Status::kOk) {
    ++counters_.bus_errors;
    return false;
  }
  if (twice && miso[1] != miso[2]) {
    ++counters_.bus_errors;
    return false;
  }
  value = miso[1];
  return true;
}

bool Adis16448::write_byte(uint8_t addr, uint8_t value) {
  const uint16_t mosi[1] = {cmd::write(addr, value)};
  uint16_t miso[1] = {};
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = 1;
  t.clock_hz = settings_.register_sclk_hz;
  t.stall_us = settings_.stall_us;
  if (spi_.transfer(t) != hal::Status::kOk) {
    ++counters_.bus_errors;
    return false;
  }
  return true;
}

bool Adis16448::write_register(uint8_t addr, uint16_t value) {
  // Low byte at addr, high byte at addr+1 (adis16448.md §4).
  return write_byte(addr, static_cast<uint8_t>(value & 0xFF)) &&
         write_byte(static_cast<uint8_t>(addr + 1), static_cast<uint8_t>(value >> 8));
}

void Adis16448::fail_bringup(const char* why) {
  ++counters_.bringup_failures;
  retry_or_fail(why);
}

void Adis16448::fail_running(const char* why) {
  ++counters_.reinits;
  post(Event::kReinit);
  retry_or_fail(why);
}

void Adis16448::retry_or_fail(const char* why) {
  if (why) {
    last_error_[0] = '\0';
    append(last_error_, why);
  }
  // A re-init from running counts as an attempt too, so a unit that comes up
  // but keeps failing ends in kFailed (attempts are forgiven after
  // kGoodSamplesToForgive good samples).
  if (bringup_attempts_ < 255) ++bringup_attempts_;
  if (bringup_attempts_ >= settings_.max_bringup_attempts) {
    if (!was_failed_) {
      ++counters_.unit_failures;
      was_failed_ = true;
      post(Event::kFailed);
    }
    // Backoff: each failure in a row doubles the wait before the next try.
    uint64_t wait_us = settings_.failed_retry_us;
    for (uint8_t i = 0; i < failures_in_row_ && wait_us < settings_.failed_retry_max_us; ++i) wait_us *= 2u;
    if (wait_us > settings_.failed_retry_max_us) wait_us = settings_.failed_retry_max_us;
    if (failures_in_row_ < 255) ++failures_in_row_;
    enter(State::kFailed, static_cast<uint32_t>(wait_us));
    return;
  }
  enter(State::kPowerOn, 0);  // try again from a reset
}

void Adis16448::note_failure() {
  if (leaky_failures_ < 255) ++leaky_failures_;
  if (leaky_failures_ > settings_.failure_threshold) fail_running("too many failures in a row");
}

void Adis16448::service() {
  const int64_t now = clock_.now_ns();
  switch (state_) {
    case State::kIdle:
    case State::kRunning:
      return;
    case State::kFailed:
      if (now < wait_until_ns_) return;
      enter(State::kPowerOn, 0);  // periodic retry of a failed unit
      [[fallthrough]];
    case State::kPowerOn:
      if (clock_.now_ns() < wait_until_ns_) return;
      if (reset_line_ != nullptr && reset_line_->set(true) == hal::Status::kOk) {
        enter(State::kResetPulse, timing::kResetPulseUs);
        return;
      }
      // No reset line: software reset through GLOB_CMD[7] (one byte write).
      if (!write_byte(reg::GLOB_CMD, static_cast<uint8_t>(glob_cmd::kSoftwareReset))) {
        fail_bringup("software reset write failed");
        return;
      }
      enter(State::kResetRecovery, timing::kResetRecoveryUs);
      return;
    case State::kResetPulse:
      if (now < wait_until_ns_) return;
      if (reset_line_ != nullptr) reset_line_->set(false);
      enter(State::kResetRecovery, timing::kResetRecoveryUs);
      return;
    case State::kResetRecovery:
      if (now < wait_until_ns_) return;
      enter(State::kCheckId, 0);
      step_check_id();
      return;
    case State::kCheckId:
      step_check_id();
      return;
    case State::kSelfTest:
      if (now < wait_until_ns_) return;
      step_self_test();
      return;
    case State::kConfigure:
      step_configure();
      return;
  }
}

void Adis16448::step_check_id() {
  uint16_t id = 0;
  if (!read_register(reg::PROD_ID, id)) {
    if (clock_.now_ns() > deadline_ns_) fail_bringup("PROD_ID read failed (bus error)");
    return;
  }
  if (id != kProdId) {
    ++counters_.prod_id_mismatches;
    const char* suffix = (id == 0x0000 || id == 0xFFFF) ? ": no answer (unit dead or not connected)"
                                                        : ": wrong part";
    set_error("PROD_ID ", id, kProdId, suffix);
    fail_bringup(nullptr);
    return;
  }
  if (!settings_.self_test) {
    enter(State::kConfigure, 0);
    step_configure();
    return;
  }
  // Start the self-test with a single write to MSC_CTRL's high byte
  // (bit 10 = bit 2 of the byte at 0x35; adis16448.md §4, EZ thread 554126).
  if (!write_byte(static_cast<uint8_t>(reg::MSC_CTRL + 1),
                  static_cast<uint8_t>(msc_ctrl::kSelfTest >> 8))) {
    fail_bringup("self-test start write failed");
    return;
  }
  enter(State::kSelfTest, timing::kSelfTestUs + kSelfTestMarginUs);
}

void Adis16448::step_self_test() {
  uint16_t msc = 0;
  if (!read_register(reg::MSC_CTRL, msc) || (msc & msc_ctrl::kSelfTest) != 0) {
    // Still running (bit 10 self-clears) or a glitch: poll until the deadline.
    if (clock_.now_ns() > deadline_ns_) fail_bringup("self-test did not finish (MSC_CTRL[10] stuck)");
    return;
  }
  uint16_t diag_stat = 0;
  if (!read_register(reg::DIAG_STAT, diag_stat, /*twice=*/false)) {
    if (clock_.now_ns() > deadline_ns_) fail_bringup("DIAG_STAT read failed after self-test");
    return;
  }
  // Gyro or accelerometer self-test failures block start-up; magnetometer and
  // barometer failures are only flagged (PX4, adis16448.md §7).
  const uint16_t blocking = diag::kGyroSelfTestMask | diag::kAcclSelfTestMask;
  mag_baro_selftest_failed_ = (diag_stat & (diag::kMagTest | diag::kBaroTest)) != 0;
  const bool generic_only = (diag_stat & diag::kSelfTestError) != 0 && !mag_baro_selftest_failed_;
  if ((diag_stat & blocking) != 0 || generic_only) {
    ++counters_.self_test_failures;
    char what[128];
    set_error("self-test failed: DIAG_STAT ", diag_stat, diag_stat, " (");
    append(last_error_, describe_diag(diag_stat, what, sizeof what));
    append(last_error_, ")");
    fail_bringup(nullptr);
    return;
  }
  enter(State::kConfigure, 0);
  step_configure();
}

void Adis16448::step_configure() {
  for (const ConfigEntry& e : config_) {
    if (!write_register(e.reg, e.set)) {
      fail_bringup("configuration write failed");
      return;
    }
  }
  for (int i = 0; i < kConfigEntries; ++i) {
    uint16_t v = 0;
    if (!read_register(config_[i].reg, v) || (v & config_[i].set) != config_[i].set ||
        (v & config_[i].clear) != 0) {
      ++counters_.config_mismatches;
      last_error_[0] = '\0';
      append(last_error_, "configuration read-back: ");
      append(last_error_, reg_name(config_[i].reg));
      append(last_error_, " ");
      append_hex16(last_error_, v);
      append(last_error_, ", want set ");
      append_hex16(last_error_, config_[i].set);
      fail_bringup(nullptr);
      return;
    }
  }
  state_ = State::kRunning;
  leaky_failures_ = 0;
  drdy_misses_in_row_ = 0;
  samples_since_check_ = 0;
  have_prev_ = false;
  identical_in_row_ = 0;
  for (uint16_t& n : channel_same_) n = 0;
  moving_in_row_ = 0;
  // moved_channels_ stays: a unit seen moving since power-on is judged from
  // its first sample after a re-initialisation, so a chip that froze while
  // it was down (a CRC fault's re-initialisation, then stuck) is not taken
  // for quiet input and fused on its frozen rates.
  // A stuck unit stays stuck through its re-initialisation: it rejoins when
  // its samples move (read()), not when its registers answer again.
  diag_error_ = false;
  good_since_up_ = 0;
  if (was_failed_ && !stuck_) {
    was_failed_ = false;
    ++counters_.recoveries;
    post(Event::kRecovered);
  } else if (!was_up_) {
    post(Event::kUp);
  }
  was_up_ = true;
}

bool Adis16448::check_config_entry(int index) {
  uint16_t v = 0;
  if (!read_register(config_[index].reg, v)) {
    note_failure();
    return true;  // a bus glitch is not a configuration change
  }
  return (v & config_[index].set) == config_[index].set && (v & config_[index].clear) == 0;
}

void Adis16448::note_drdy_timeout() {
  if (state_ != State::kRunning) return;
  ++counters_.drdy_timeouts;
  if (drdy_misses_in_row_ < 255) ++drdy_misses_in_row_;
  if (drdy_misses_in_row_ >= settings_.drdy_timeouts_to_reinit) fail_running("data-ready line silent");
}

Adis16448::FrozenCheck Adis16448::check_frozen(const uint16_t (&data)[burst::kDataWords]) {
  if (settings_.stuck_samples == 0) return FrozenCheck::kOk;
  // Gyro and accelerometer words (two's complement, data[0..5]: the burst
  // has XGYRO..ZACCL in a row): near full scale a clipped channel reads its
  // limit steadily, which is not a frozen chip. Within 2 % of the ranges
  // (1000 deg/s, 18 g) counts as clipped.
  static_assert(burst::kAccl - burst::kGyro == 3, "gyro then accelerometer words");
  constexpr int32_t kGyroLimit = static_cast<int32_t>(0.98f * 1000.0f / scale::kGyroDpsPerLsb);
  constexpr int32_t kAcclLimit = static_cast<int32_t>(0.98f * 18.0f / scale::kAcclGPerLsb);
  uint16_t longest = 0;
  bool all_moving = true;
  for (int c = 0; c < kInertialChannels; ++c) {
    const int32_t v = static_cast<int16_t>(data[c]);
    const int32_t lim = c < 3 ? kGyroLimit : kAcclLimit;
    const bool at_limit = v >= lim || v <= -lim;
    uint16_t& n = channel_same_[c];
    if (have_prev_ && data[c] == prev_words_[c] && !at_limit) {
      if (n < 0xFFFF) ++n;
    } else {
      if (have_prev_) moved_channels_ = static_cast<uint8_t>(moved_channels_ | (1u << c));
      n = 0;
    }
    if (n > longest) longest = n;
    all_moving = all_moving && (n == 0 || at_limit);
  }
  // Judged once every channel has moved since power-on (or while stuck): a
  // unit whose output has never changed is quiet input (a replay's pre-roll,
  // a noiseless simulation at rest), not a chip that stopped.
  const bool armed = moved_channels_ == (1u << kInertialChannels) - 1u;
  if (!armed && !stuck_) return FrozenCheck::kOk;
  if (longest + 1u >= settings_.stuck_samples) return FrozenCheck::kStuck;
  if (stuck_) {
    moving_in_row_ = all_moving ? static_cast<uint16_t>(moving_in_row_ + 1u) : 0u;
    if (moving_in_row_ < settings_.moving_samples) return FrozenCheck::kWithhold;
    stuck_ = false;  // moving again: it rejoins with this sample
    if (was_failed_) {
      was_failed_ = false;
      ++counters_.recoveries;
      post(Event::kRecovered);
    }
  }
  if (settings_.frozen_samples > 0 && longest + 1u >= settings_.frozen_samples) return FrozenCheck::kWithhold;
  return FrozenCheck::kOk;
}

ReadResult Adis16448::read(Sample& out, int64_t t_ns) {
  if (state_ != State::kRunning) return ReadResult::kNotRunning;

  uint16_t mosi[burst::kWords] = {cmd::kBurst};
  uint16_t miso[burst::kWords] = {};
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = settings_.require_crc ? burst::kWords : burst::kWords - 1;
  t.clock_hz = settings_.burst_sclk_hz;
  t.stall_us = settings_.stall_us;
  t.hold_cs = true;
  if (spi_.transfer(t) != hal::Status::kOk) {
    ++counters_.bus_errors;
    note_failure();
    return ReadResult::kBusError;
  }
  uint16_t data[burst::kDataWords];
  for (size_t i = 0; i < burst::kDataWords; ++i) data[i] = miso[burst::kGyro + i];

  if (settings_.require_crc && burst_crc(data, burst::kDataWords) != miso[burst::kCrc]) {
    ++counters_.crc_errors;
    note_failure();
    return ReadResult::kCrcError;
  }
  const uint16_t diag_stat = miso[burst::kDiag];
  if ((diag_stat & diag::kSpiFailure) != 0) {
    ++counters_.spi_failures;
    note_failure();
    return ReadResult::kSpiFailure;
  }

  // A real sensor's noise never repeats all eleven words; a frozen one does.
  bool same = have_prev_;
  for (size_t i = 0; same && i < burst::kDataWords; ++i) same = data[i] == prev_words_[i];
  if (same) {
    ++counters_.repeated_samples;
    if (identical_in_row_ < 0xFFFF) ++identical_in_row_;
  } else {
    identical_in_row_ = 0;
  }
  const FrozenCheck frozen = check_frozen(data);
  for (size_t i = 0; i < burst::kDataWords; ++i) prev_words_[i] = data[i];
  have_prev_ = true;
  if (frozen == FrozenCheck::kStuck) {
    ++counters_.withheld_samples;
    if (!stuck_) ++counters_.stuck_events;
    stuck_ = true;
    fail_running("output stuck (a channel frozen)");
    return ReadResult::kFrozen;
  }
  if (frozen == FrozenCheck::kWithhold) {
    ++counters_.withheld_samples;
    drdy_misses_in_row_ = 0;
    return ReadResult::kFrozen;
  }

  out.t_ns = t_ns;
  out.diag_stat = diag_stat;
  convert_burst(data, out);
  ++counters_.samples_ok;
  if (leaky_failures_ > 0) --leaky_failures_;
  drdy_misses_in_row_ = 0;
  if (good_since_up_ < kGoodSamplesToForgive && ++good_since_up_ == kGoodSamplesToForgive) {
    bringup_attempts_ = 0;
    failures_in_row_ = 0;
  }

  // Round-robin configuration check, one register per period (PX4).
  if (++samples_since_check_ >= settings_.config_check_every) {
    samples_since_check_ = 0;
    const int i = next_check_;
    next_check_ = (next_check_ + 1) % kConfigEntries;
    if (!check_config_entry(i)) {
      ++counters_.config_mismatches;
      fail_running("configuration changed while running");
      // The sample itself passed its CRC: still deliver it.
    }
  }

  diag_error_ = (diag_stat & diag::kErrorMask) != 0;
  if (diag_error_) {
    ++counters_.diag_errors;
    return ReadResult::kDiagError;
  }
  return ReadResult::kOk;
}

}  // namespace adis16448
