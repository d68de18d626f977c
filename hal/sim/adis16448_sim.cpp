// Register-level ADIS16448 model. Chip facts: shared/reference/adis16448.md
// (cited as §n below); modelling choices: hal/sim/README.md.
//
// Time is lazy: nothing runs until the chip is touched (a transfer, the reset
// line, a data-ready query). Each touch first calls advance_to(now), which
// replays every output-sample instant up to now in order, one source call per
// output sample, jumping over internal ticks arithmetically (a long idle gap
// costs one call per output sample, not one per 819.2 Hz tick).
#include "hal/sim/adis16448_sim.hpp"

#include <cmath>

#include "adis16448/registers.hpp"

namespace hal::sim {

namespace {

namespace reg = adis16448::reg;
namespace timing = adis16448::timing;
namespace msc = adis16448::msc_ctrl;
namespace diag = adis16448::diag;
namespace scale = adis16448::scale;

// Internal tick period 1/819.2 s = 10^10 / 8192 ns (§3), as a fraction in
// integer ns so that tick times never drift (no float, no double).
constexpr int64_t kTickNum = 10'000'000'000;
constexpr int64_t kTickDen = 8192;
// clock_error_ppm is clamped to this so the period stays positive and sane.
constexpr int32_t kMaxPpm = 500'000;

constexpr int64_t us_to_ns(uint32_t us) { return static_cast<int64_t>(us) * 1000; }

constexpr int64_t gcd(int64_t a, int64_t b) {
  while (b != 0) {
    const int64_t r = a % b;
    a = b;
    b = r;
  }
  return a;
}

// floor(a * b / c) and the remainder, for a, b >= 0 and 0 < c < 2^63, with a
// 128-bit intermediate built from 32-bit limbs: the Cortex-M4 build has no
// __int128. The quotient must fit 64 bits (callers' ranges guarantee it).
uint64_t mul_div(uint64_t a, uint64_t b, uint64_t c, uint64_t& rem) {
  const uint64_t a_lo = a & 0xFFFF'FFFFu, a_hi = a >> 32;
  const uint64_t b_lo = b & 0xFFFF'FFFFu, b_hi = b >> 32;
  const uint64_t ll = a_lo * b_lo, lh = a_lo * b_hi, hl = a_hi * b_lo, hh = a_hi * b_hi;
  const uint64_t mid = (ll >> 32) + (lh & 0xFFFF'FFFFu) + (hl & 0xFFFF'FFFFu);
  const uint64_t lo = (ll & 0xFFFF'FFFFu) | (mid << 32);
  const uint64_t hi = hh + (lh >> 32) + (hl >> 32) + (mid >> 32);
  if (hi == 0) {  // the product fits in 64 bits (every tick of a run under ~5 years)
    rem = lo % c;
    return lo / c;
  }
  uint64_t r = hi % c;
  uint64_t q = 0;
  for (int bit = 63; bit >= 0; --bit) {
    r = (r << 1) | ((lo >> bit) & 1u);  // r < c < 2^63: no overflow
    if (r >= c) {
      r -= c;
      q |= uint64_t{1} << bit;
    }
  }
  rem = r;
  return q;
}

// Round to nearest (half away from zero) and saturate to [lo, hi]. NaN maps
// to 0: a real sensor cannot output NaN, and the probe path must not pass one on.
int32_t quantize(float value, float per_lsb, int32_t lo, int32_t hi) {
  if (std::isnan(value)) return 0;
  const float lsb = value / per_lsb;
  if (lsb <= static_cast<float>(lo)) return lo;
  if (lsb >= static_cast<float>(hi)) return hi;
  return static_cast<int32_t>(std::lround(lsb));
}

// Signed output: the range limit (in physical units) sets the saturation code.
uint16_t quantize_signed(float value, float per_lsb, float range) {
  const int32_t limit = static_cast<int32_t>(std::lround(range / per_lsb));
  return static_cast<uint16_t>(static_cast<int16_t>(quantize(value, per_lsb, -limit, limit)));
}

constexpr bool writable(uint8_t addr) {
  // Offsets, HIC/SIC, GPIO_CTRL, MSC_CTRL, SMPL_PRD, SENS_AVG, GLOB_CMD and the
  // alarm registers; everything else (outputs, SEQ_CNT, DIAG_STAT, IDs,
  // FLASH_CNT, reserved addresses) ignores writes (§1).
  return (addr >= reg::XGYRO_OFF && addr <= reg::SENS_AVG) || addr == reg::GLOB_CMD ||
         (addr >= reg::ALM_MAG1 && addr <= reg::ALM_CTRL);
}

constexpr size_t idx(uint8_t addr) { return addr / 2u; }

}  // namespace

// ---------------------------------------------------------------------------
// Construction and defaults

Adis16448Sim::Adis16448Sim(SampleSource& source, const Adis16448SimSettings& settings)
    : source_(source), settings_(settings) {
  // A unit whose clock runs fast by p ppm ticks every (1/819.2 s) / (1 + p·1e-6):
  // period = 10^10 · 10^6 / (8192 · (10^6 + p)) ns, reduced so products stay small.
  int32_t ppm = settings_.clock_error_ppm;
  if (ppm > kMaxPpm) ppm = kMaxPpm;
  if (ppm < -kMaxPpm) ppm = -kMaxPpm;
  settings_.clock_error_ppm = ppm;
  const int64_t num = kTickNum * 1'000'000;  // 10^16: fits int64
  const int64_t den = kTickDen * (1'000'000 + ppm);
  const int64_t g = gcd(num, den);
  tick_num_ = num / g;
  tick_den_ = den / g;
  tick_base_ns_ = settings_.power_on_ns + settings_.phase_ns;
  // Power-on start-up (PX4's 205 ms, §4): no samples and no access before it.
  busy_until_ns_ = settings_.power_on_ns + us_to_ns(timing::kPowerOnUs);
  load_defaults();
}

void Adis16448Sim::load_defaults() {
  regs_.fill(0);
  regs_[idx(reg::MSC_CTRL)] = msc::kDefault;                 // 0x0006 (§6)
  regs_[idx(reg::SMPL_PRD)] = adis16448::smpl_prd::kDefault;  // 0x0001 (§3)
  regs_[idx(reg::SENS_AVG)] = adis16448::sens_avg::kDefault;  // 0x0402 (§3)
  regs_[idx(reg::LOT_ID1)] = settings_.lot_id1;
  regs_[idx(reg::LOT_ID2)] = settings_.lot_id2;
  regs_[idx(reg::SERIAL_NUM)] = settings_.serial_num;
  regs_[idx(reg::PROD_ID)] = adis16448::kProdId;  // reads come from faults().prod_id
}

// ---------------------------------------------------------------------------
// Sample clock

int64_t Adis16448Sim::tick_time_ns(int64_t tick) const {
  uint64_t rem = 0;
  return tick_base_ns_ + static_cast<int64_t>(mul_div(static_cast<uint64_t>(tick),
                                                      static_cast<uint64_t>(tick_num_),
                                                      static_cast<uint64_t>(tick_den_), rem));
}

int64_t Adis16448Sim::first_tick_at_or_after(int64_t t_ns) const {
  // Smallest k >= 0 with floor(k·num/den) >= d  <=>  k >= d·den/num.
  const int64_t d = t_ns - tick_base_ns_;
  if (d <= 0) return 0;
  uint64_t rem = 0;
  const uint64_t q = mul_div(static_cast<uint64_t>(d), static_cast<uint64_t>(tick_den_),
                             static_cast<uint64_t>(tick_num_), rem);
  return static_cast<int64_t>(q) + (rem != 0 ? 1 : 0);
}

unsigned Adis16448Sim::decimation() const {
  return adis16448::smpl_prd::decimation(regs_[idx(reg::SMPL_PRD)]);
}

bool Adis16448Sim::internal_clock() const {
  return (regs_[idx(reg::SMPL_PRD)] & adis16448::smpl_prd::kInternalClock) != 0;
}

// The next internal tick that will produce an output sample, given the state
// now; false when none can (exhausted, RST held, external clock selected).
bool Adis16448Sim::find_next_sample(int64_t& tick) const {
  if (exhausted_ || in_reset_) return false;
  if (prefetched_) {  // already announced on data-ready: delivered as scheduled
    tick = prefetch_tick_;
    return true;
  }
  if (!internal_clock()) return false;
  int64_t from = first_tick_at_or_after(busy_until_ns_);
  if (next_tick_ > from) from = next_tick_;
  // Output on ticks whose index is a multiple of 2^D (§3: rate 819.2 / 2^D).
  const int64_t step = int64_t{1} << decimation();
  tick = (from + step - 1) / step * step;
  return true;
}

void Adis16448Sim::drop_prefetch() {
  if (!prefetched_) return;
  prefetched_ = false;
  // The source has seen this instant: never ask it for an earlier one.
  if (next_tick_ <= prefetch_tick_) next_tick_ = prefetch_tick_ + 1;
}

void Adis16448Sim::advance_to(int64_t t_ns) {
  if (self_test_running_ && t_ns >= self_test_done_ns_) finish_self_test();
  for (;;) {
    int64_t tick = 0;
    if (!find_next_sample(tick)) {
      // Ticks that pass while no sample can be produced are gone for good.
      if (!exhausted_) {
        const int64_t past = first_tick_at_or_after(t_ns + 1);
        if (next_tick_ < past) next_tick_ = past;
      }
      return;
    }
    const int64_t t_tick = tick_time_ns(tick);
    if (t_tick > t_ns) return;
    PhysicalSample s{};
    bool ok = true;
    if (prefetched_) {
      s = prefetch_;
      prefetched_ = false;
    } else {
      ok = source_.sample_at(t_tick, s);
    }
    next_tick_ = tick + 1;
    if (!ok) {
      exhausted_ = true;
      return;
    }
    apply_sample(s);
  }
}

void Adis16448Sim::apply_sample(const PhysicalSample& s) {
  ++samples_produced_;
  // Stuck: the front end froze; data-ready still toggles, outputs, SEQ_CNT and
  // the new-data flag hold.
  if (faults_.stuck) return;
  // Scale factors and ranges: §2. SENS_AVG's Bartlett filter is not modelled:
  // the source already gives the value at the sample instant.
  for (size_t i = 0; i < 3; ++i) {
    regs_[idx(reg::XGYRO_OUT) + i] =
        quantize_signed(s.gyro_dps[i], scale::kGyroDpsPerLsb, scale::kGyroRangeDps);
    regs_[idx(reg::XACCL_OUT) + i] =
        quantize_signed(s.accel_g[i], scale::kAcclGPerLsb, scale::kAcclRangeG);
    regs_[idx(reg::XMAGN_OUT) + i] =
        quantize_signed(s.mag_mgauss[i], scale::kMagnMgaussPerLsb, scale::kMagnRangeMgauss);
  }
  // BARO_OUT is unsigned (§2: ADI's 0xC13C = 989 mbar only makes sense so).
  regs_[idx(reg::BARO_OUT)] =
      static_cast<uint16_t>(quantize(s.baro_mbar, scale::kBaroMbarPerLsb, 0, 0xFFFF));
  // TEMP_OUT: 12-bit two's complement, 0 = 31 °C, sign-extended to 16 bits
  // (§2: ADI's 0xFF6C = 20.07 °C).
  const int32_t temp = quantize(s.temp_c - scale::kTempOffsetC, scale::kTempCPerLsb, -2048, 2047);
  regs_[idx(reg::TEMP_OUT)] = static_cast<uint16_t>(static_cast<int16_t>(temp));
  // SEQ_CNT's real meaning is unverified (§6, "MAGN_OUT and BARO_OUT
  // counter"): here it counts every output sample, wrapping at 16 bits.
  regs_[idx(reg::SEQ_CNT)] = static_cast<uint16_t>(regs_[idx(reg::SEQ_CNT)] + 1u);
  // Mag and baro are refreshed with every sample here, so DIAG_STAT[7] too.
  regs_[idx(reg::DIAG_STAT)] = static_cast<uint16_t>(regs_[idx(reg::DIAG_STAT)] | diag::kNewMagBaro);
}

void Adis16448Sim::finish_self_test() {
  self_test_running_ = false;
  regs_[idx(reg::MSC_CTRL)] = static_cast<uint16_t>(regs_[idx(reg::MSC_CTRL)] & ~msc::kSelfTest);
  constexpr uint16_t kResultBits = static_cast<uint16_t>(
      diag::kSelfTestError | diag::kGyroSelfTestMask | diag::kAcclSelfTestMask);
  uint16_t d = static_cast<uint16_t>(regs_[idx(reg::DIAG_STAT)] & ~kResultBits);
  if (faults_.self_test_fails) {
    faults_.self_test_fails = false;  // "the next self-test" fails: consumed
    d = static_cast<uint16_t>(d | kResultBits);
  }
  regs_[idx(reg::DIAG_STAT)] = d;
}

int64_t Adis16448Sim::next_data_ready_after(int64_t t_ns) {
  advance_to(t_ns);
  const uint16_t ctrl = regs_[idx(reg::MSC_CTRL)];
  // The sim's data-ready input is wired to DIO1 (lines.hpp): MSC_CTRL[0] = 1
  // moves the signal to DIO2, so DIO1 stays quiet. Polarity (bit 1) is not
  // modelled: the reported edge is the data-valid instant.
  if (faults_.dead || faults_.no_data_ready || (ctrl & msc::kDrEnable) == 0 ||
      (ctrl & msc::kDrDio2) != 0) {
    return kNoEdge;
  }
  int64_t tick = 0;
  if (!find_next_sample(tick)) return kNoEdge;
  if (!prefetched_) {
    // Fetch now so that an exhausted source is known before the edge is
    // promised; the values land in the registers at the sample instant.
    if (!source_.sample_at(tick_time_ns(tick), prefetch_)) {
      exhausted_ = true;
      next_tick_ = tick + 1;
      return kNoEdge;
    }
    prefetched_ = true;
    prefetch_tick_ = tick;
  }
  return tick_time_ns(prefetch_tick_);
}

// ---------------------------------------------------------------------------
// Reset

void Adis16448Sim::set_reset(bool active, int64_t t_ns) {
  advance_to(t_ns);
  if (active) {
    if (in_reset_) return;
    in_reset_ = true;
    drop_prefetch();
    self_test_running_ = false;
    load_defaults();
    pending_miso_ = 0;
  } else if (in_reset_) {
    in_reset_ = false;
    // Reset recovery, 90 ms after RST is released (§4).
    const int64_t ready = t_ns + us_to_ns(timing::kResetRecoveryUs);
    if (ready > busy_until_ns_) busy_until_ns_ = ready;
  }
}

void Adis16448Sim::software_reset(int64_t t_ns) {
  drop_prefetch();
  self_test_running_ = false;
  load_defaults();
  pending_miso_ = 0;
  const int64_t ready = t_ns + us_to_ns(timing::kResetRecoveryUs);
  if (ready > busy_until_ns_) busy_until_ns_ = ready;
}

// ---------------------------------------------------------------------------
// Bus side

bool Adis16448Sim::busy_at(int64_t t_ns) const { return in_reset_ || t_ns < busy_until_ns_; }

void Adis16448Sim::begin_assertion(int64_t start_ns, int64_t duration_ns, uint32_t clock_hz,
                                   uint32_t max_hz) {
  // §4: SCLK <= 2 MHz for registers, <= 1 MHz in a burst.
  if (clock_hz > max_hz) ++violations_.sclk_too_fast;
  // §4: a stall between chip-select assertions (datasheet value unverified;
  // timing::kStallUs is the conservative 40 µs).
  if (start_ns - last_cs_release_ns_ < us_to_ns(timing::kStallUs)) ++violations_.stall_too_short;
  last_cs_release_ns_ = start_ns + duration_ns;
}

void Adis16448Sim::on_transfer(const hal::SpiTransfer& t, int64_t t_ns) {
  if (t.mosi == nullptr || t.miso == nullptr || t.words == 0 || t.clock_hz == 0) return;
  if (t.hold_cs && t.words > 1) {
    handle_burst(t, t_ns);
    return;
  }
  // One assertion per word (a one-word held transfer is electrically a frame).
  const int64_t step = spi_assertion_ns(1, t.clock_hz) + us_to_ns(t.stall_us);
  for (size_t i = 0; i < t.words; ++i) {
    const uint16_t mosi = t.mosi[i];  // read before writing: mosi may alias miso
    handle_frame(mosi, t.miso[i], t_ns + static_cast<int64_t>(i) * step, t.clock_hz);
  }
}

void Adis16448Sim::handle_frame(uint16_t mosi, uint16_t& miso, int64_t t_ns, uint32_t clock_hz) {
  advance_to(t_ns);
  begin_assertion(t_ns, spi_assertion_ns(1, clock_hz), clock_hz, timing::kMaxSclkHz);
  const bool busy = busy_at(t_ns);
  if (busy) ++violations_.access_in_reset;
  if (faults_.dead) {
    miso = faults_.dead_miso;
    return;
  }
  if (busy) {  // the chip does not answer or decode while starting up
    miso = 0;
    pending_miso_ = 0;
    return;
  }
  // MISO of this frame is the reply to the previous command (§4).
  uint16_t out = pending_miso_;
  if (faults_.corrupt_next_frames > 0) {
    --faults_.corrupt_next_frames;
    out = static_cast<uint16_t>(out ^ (1u << (next_random() % 16u)));
  }
  miso = out;
  const uint8_t addr = static_cast<uint8_t>((mosi >> 8) & 0x7Fu);
  if ((mosi & 0x8000u) != 0) {
    pending_miso_ = 0;  // what follows a write is not documented: 0x0000
    write_byte(addr, static_cast<uint8_t>(mosi & 0xFFu), t_ns);
  } else {
    pending_miso_ = read_register(addr);
  }
}

void Adis16448Sim::handle_burst(const hal::SpiTransfer& t, int64_t t_ns) {
  advance_to(t_ns);
  const uint16_t command = t.mosi[0];
  const bool is_burst = command == adis16448::cmd::kBurst;
  begin_assertion(t_ns, spi_assertion_ns(t.words, t.clock_hz), t.clock_hz,
                  is_burst ? timing::kMaxBurstSclkHz : timing::kMaxSclkHz);
  // §5: 14 words with CRC; 13 (no CRC word) is accepted too.
  constexpr size_t kFull = adis16448::burst::kWords;
  if (!is_burst || (t.words != kFull && t.words != kFull - 1)) ++violations_.bad_burst_length;
  const bool busy = busy_at(t_ns);
  if (busy) ++violations_.access_in_reset;
  if (faults_.dead || busy || !is_burst) {
    // Dead: dead_miso throughout. Busy: nothing. A held-CS transfer that is
    // not a burst command: the chip decodes nothing (it needs CS to toggle
    // between frames); only the pending word comes out.
    if (faults_.dead) {
      for (size_t i = 0; i < t.words; ++i) t.miso[i] = faults_.dead_miso;
      return;
    }
    t.miso[0] = busy ? uint16_t{0} : pending_miso_;
    for (size_t i = 1; i < t.words; ++i) t.miso[i] = 0;
    pending_miso_ = 0;
    return;
  }
  std::array<uint16_t, kFull> w{};
  w[0] = pending_miso_;
  w[adis16448::burst::kDiag] = read_register(reg::DIAG_STAT);  // clears latched bits like a read
  for (size_t i = 0; i < adis16448::burst::kDataWords; ++i) {
    w[adis16448::burst::kGyro + i] = regs_[idx(reg::XGYRO_OUT) + i];
  }
  const bool crc_on = (regs_[idx(reg::MSC_CTRL)] & msc::kBurstCrc) != 0;
  if (crc_on) {
    w[adis16448::burst::kCrc] =
        adis16448::burst_crc(&w[adis16448::burst::kGyro], adis16448::burst::kDataWords);
  }
  // Faults act after the CRC is computed, as a bit error on the wire would.
  if (faults_.corrupt_next_bursts > 0) {
    --faults_.corrupt_next_bursts;
    const uint32_t r = next_random();
    const size_t word = adis16448::burst::kGyro + (r >> 4) % adis16448::burst::kDataWords;
    w[word] = static_cast<uint16_t>(w[word] ^ (1u << (r & 0xFu)));
  }
  if (crc_on && t.words >= kFull && faults_.bad_crc_next_bursts > 0) {
    --faults_.bad_crc_next_bursts;
    w[adis16448::burst::kCrc] =
        static_cast<uint16_t>(w[adis16448::burst::kCrc] ^ (1u << (next_random() % 16u)));
  }
  for (size_t i = 0; i < t.words; ++i) t.miso[i] = i < kFull ? w[i] : 0;
  pending_miso_ = 0;  // what follows a burst is not documented: 0x0000
}

uint16_t Adis16448Sim::read_register(uint8_t addr) {
  const uint8_t base = static_cast<uint8_t>(addr & 0x7Eu);  // the low-byte address
  if (base == reg::DIAG_STAT) {
    const uint16_t v = static_cast<uint16_t>(regs_[idx(base)] | faults_.force_diag);
    regs_[idx(base)] = 0;  // latched bits clear on read; forced bits persist
    return v;
  }
  return peek(base);
}

uint16_t Adis16448Sim::peek(uint8_t addr) const {
  const uint8_t base = static_cast<uint8_t>(addr & 0x7Eu);
  if (base >= reg::kEnd) return 0;
  if (base == reg::PROD_ID) return faults_.prod_id;
  if (base == reg::GLOB_CMD) return 0;  // command register: reads 0
  if (base == reg::DIAG_STAT) return static_cast<uint16_t>(regs_[idx(base)] | faults_.force_diag);
  return regs_[idx(base)];
}

void Adis16448Sim::write_byte(uint8_t addr, uint8_t value, int64_t t_ns) {
  const uint8_t base = static_cast<uint8_t>(addr & 0x7Eu);
  if (base >= reg::kEnd || !writable(base)) return;
  const bool high = (addr & 1u) != 0;
  if (base == reg::GLOB_CMD) {
    const uint16_t command = high ? static_cast<uint16_t>(value << 8) : value;
    // Bit 7 software reset (§6). Flash update, factory restore and bias null
    // are accepted and ignored (not modelled).
    if ((command & adis16448::glob_cmd::kSoftwareReset) != 0) software_reset(t_ns);
    return;
  }
  const uint16_t old = regs_[idx(base)];
  uint16_t v = high ? static_cast<uint16_t>((old & 0x00FFu) | (value << 8))
                    : static_cast<uint16_t>((old & 0xFF00u) | value);
  if (base == reg::MSC_CTRL) {
    // Flash-checksum test (bit 11) completes at once and passes.
    v = static_cast<uint16_t>(v & ~msc::kFlashTest);
    // Self-test (bit 10): starts when written 1, reads 1 while running, then
    // self-clears; writing 0 does not abort it (§6, 45 ms per §4).
    if ((v & msc::kSelfTest) != 0 && !self_test_running_) {
      self_test_running_ = true;
      self_test_done_ns_ = t_ns + us_to_ns(timing::kSelfTestUs);
    }
    v = static_cast<uint16_t>((v & ~msc::kSelfTest) | (self_test_running_ ? msc::kSelfTest : 0u));
  }
  regs_[idx(base)] = v;
  // Switching to the external clock (SMPL_PRD[0] = 0) stops sampling at once.
  if (base == reg::SMPL_PRD && !internal_clock()) drop_prefetch();
}

uint32_t Adis16448Sim::next_random() {
  // xorshift32: deterministic, so a failing fault test reproduces exactly.
  uint32_t x = rng_;
  x ^= x << 13;
  x ^= x >> 17;
  x ^= x << 5;
  rng_ = x;
  return x;
}

}  // namespace hal::sim
