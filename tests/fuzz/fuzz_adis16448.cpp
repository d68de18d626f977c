// libFuzzer target: the ADIS16448 driver's decode of what the chip shifts
// out (drivers/adis16448/adis16448.cpp): bring-up answers, the burst, its
// CRC and DIAG_STAT, the conversion to physical units.
// Input: byte 0 picks the mode (mod 3), the rest is
//   - 0: raw MISO: every word the driver reads comes from the input (then
//        zeros), through bring-up and reads, whatever it asks;
//   - 1: bursts: 11 data words, DIAG_STAT and a CRC from the input, for
//        convert_burst, burst_crc and describe_diag directly;
//   - 2: a recipe on the register-level simulated chip (hal/sim): the driver
//        comes up on it, then each burst is passed through, has one bit of
//        a data or CRC word flipped, or has its data and DIAG_STAT replaced
//        from the input with a correct CRC, as the input says.
// Checks, and traps when one breaks:
//  1. no crash under ASan/UBSan; counters never go down; last_error() and
//     describe_diag() are terminated and fit their buffers;
//  2. a delivered sample is finite and within what 16 bits at the datasheet
//     scales can say; burst_crc equals the bitwise definition, and one
//     flipped bit always changes it;
//  3. recipe: a flipped bit is always kCrcError; replaced words with a good
//     CRC give kSpiFailure exactly when DIAG_STAT[3] is set, and a sample
//     that is delivered is convert_burst of exactly those words.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "adis16448/adis16448.hpp"
#include "hal/sim/adis16448_sim.hpp"
#include "hal/sim/clock.hpp"
#include "hal/sim/lines.hpp"
#include "hal/sim/sample.hpp"

using namespace adis16448;

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

struct Bytes {
  const uint8_t* p;
  size_t n;
  uint8_t byte() {
    if (n == 0) return 0;
    --n;
    return *p++;
  }
  uint16_t word() { return static_cast<uint16_t>(byte() << 8 | byte()); }
};

bool bounded(const Sample& s) {
  for (int k = 0; k < 3; ++k) {
    if (!(std::fabs(s.gyro_dps[k]) <= 32768.0f * scale::kGyroDpsPerLsb)) return false;
    if (!(std::fabs(s.accel_g[k]) <= 32768.0f * scale::kAcclGPerLsb)) return false;
    if (!(std::fabs(s.mag_mgauss[k]) <= 32768.0f * scale::kMagnMgaussPerLsb)) return false;
  }
  return std::isfinite(s.baro_mbar) && std::isfinite(s.temp_c) && s.baro_mbar >= 0.0f &&
         s.baro_mbar <= 65536.0f * scale::kBaroMbarPerLsb && std::fabs(s.temp_c) < 400.0f;
}

bool same_sample(const Sample& a, const Sample& b) {
  return std::memcmp(a.gyro_dps, b.gyro_dps, sizeof a.gyro_dps) == 0 &&
         std::memcmp(a.accel_g, b.accel_g, sizeof a.accel_g) == 0 &&
         std::memcmp(a.mag_mgauss, b.mag_mgauss, sizeof a.mag_mgauss) == 0 && a.baro_mbar == b.baro_mbar &&
         a.temp_c == b.temp_c;
}

bool counters_grew(const Counters& a, const Counters& b) {
  const uint32_t* x = reinterpret_cast<const uint32_t*>(&a);
  const uint32_t* y = reinterpret_cast<const uint32_t*>(&b);
  for (size_t i = 0; i < sizeof(Counters) / sizeof(uint32_t); ++i) {
    if (y[i] < x[i]) return false;
  }
  return true;
}

void check_text(const char* s, size_t cap) {
  check(s != nullptr);
  check(std::memchr(s, 0, cap) != nullptr);
}

// Mode 0: a chip that answers whatever the input says.
class RawChip final : public hal::SpiDevice {
 public:
  explicit RawChip(Bytes& in) : in_(in) {}
  hal::Status transfer(const hal::SpiTransfer& t) override {
    check(t.words >= 1 && t.words <= burst::kWords && t.mosi != nullptr && t.miso != nullptr);
    if ((in_.n & 63) == 1) return hal::Status::kIoError;
    for (size_t i = 0; i < t.words; ++i) t.miso[i] = in_.word();
    return hal::Status::kOk;
  }
  uint8_t chip_select() const override { return 0; }

 private:
  Bytes& in_;
};

void raw_mode(Bytes in) {
  hal::sim::SimClock clock{0};
  RawChip chip(in);
  Settings settings;
  settings.self_test = (in.byte() & 1) != 0;
  settings.require_crc = (in.byte() & 1) != 0;
  Adis16448 driver(chip, clock, nullptr, settings);
  driver.start(1'000'000);
  Counters before = driver.counters();
  for (int step = 0; step < 4000 && in.n > 0; ++step) {
    driver.service();
    Sample s;
    const ReadResult r = driver.read(s, clock.now_ns());
    if (r == ReadResult::kOk || r == ReadResult::kDiagError) check(bounded(s));
    check(counters_grew(before, driver.counters()));
    before = driver.counters();
    check(static_cast<uint8_t>(driver.state()) <= static_cast<uint8_t>(State::kFailed));
    check_text(driver.last_error(), 256);
    clock.delay_us(1000);
  }
}

void burst_mode(Bytes in) {
  uint16_t words[burst::kDataWords];
  for (uint16_t& w : words) w = in.word();
  Sample s;
  convert_burst(words, s);
  check(bounded(s));
  const uint16_t crc = burst_crc(words, burst::kDataWords);
  check(crc == burst_crc_bitwise(words, burst::kDataWords));
  const uint8_t bit = in.byte();
  words[(bit >> 4) % burst::kDataWords] ^= static_cast<uint16_t>(1u << (bit & 15));
  check(burst_crc(words, burst::kDataWords) != crc);
  char buf[256];
  const size_t cap = 1 + in.byte() % sizeof buf;
  const uint16_t diag_stat = in.word();
  check(describe_diag(diag_stat, buf, cap) == buf);
  check(std::strlen(buf) < cap);
}

// Mode 2: the simulated chip, its bursts altered on the way to the driver.
class FixedSource final : public hal::sim::SampleSource {
 public:
  int64_t calls = 0;
  bool sample_at(int64_t, hal::sim::PhysicalSample& out) override {
    ++calls;
    const float odd = static_cast<float>(calls % 2);
    for (int k = 0; k < 3; ++k) {
      out.gyro_dps[k] = 1.0f + k + odd * 0.04f;
      out.accel_g[k] = 0.1f * k + odd / 1200.0f;
      out.mag_mgauss[k] = 100.0f * k;
    }
    out.baro_mbar = 990.0f;
    out.temp_c = 25.0f;
    return true;
  }
};

class Tamper final : public hal::SpiDevice {
 public:
  Tamper(hal::SpiDevice& inner, Bytes& in) : inner_(inner), in_(in) {}
  hal::Status transfer(const hal::SpiTransfer& t) override {
    const hal::Status st = inner_.transfer(t);
    if (st != hal::Status::kOk || !armed || t.words != burst::kWords || t.mosi[0] != cmd::kBurst) return st;
    action = in_.byte() % 3;
    if (action == 1) {
      const uint8_t b = in_.byte();
      t.miso[burst::kGyro + b % (burst::kDataWords + 1)] ^= static_cast<uint16_t>(1u << (in_.byte() & 15));
    } else if (action == 2) {
      t.miso[burst::kDiag] = in_.word();
      for (size_t i = 0; i < burst::kDataWords; ++i) t.miso[burst::kGyro + i] = in_.word();
      t.miso[burst::kCrc] = burst_crc(t.miso + burst::kGyro, burst::kDataWords);
    }
    std::memcpy(sent, t.miso, sizeof sent);
    return st;
  }
  uint8_t chip_select() const override { return inner_.chip_select(); }
  bool armed = false;
  uint8_t action = 0;
  uint16_t sent[burst::kWords] = {};

 private:
  hal::SpiDevice& inner_;
  Bytes& in_;
};

void recipe_mode(Bytes in) {
  constexpr int64_t kPowerOnNs = -1'250'000'000;
  FixedSource source;
  hal::sim::SimClock clock{kPowerOnNs};
  hal::sim::Adis16448SimSettings cs;
  cs.power_on_ns = kPowerOnNs;
  hal::sim::Adis16448Sim chip(source, cs);
  hal::sim::SimSpiBus bus{clock};
  bus.attach(0, &chip);
  hal::sim::SimDataReady drdy{clock, chip};
  hal::sim::SimResetLine reset{clock, chip};
  Tamper tamper(bus.device(0), in);
  Settings settings;
  settings.frozen_samples = 0;  // the replaced words may repeat: judge the decode, not the freeze check
  settings.stuck_samples = 0;
  Adis16448 driver(tamper, clock, &reset, settings);
  driver.start();
  for (int i = 0; i < 3000 && !driver.running(); ++i) {
    driver.service();
    clock.delay_us(1000);
  }
  check(driver.running());
  tamper.armed = true;
  for (int i = 0; i < 64 && in.n > 0; ++i) {
    int64_t edge = 0;
    if (drdy.wait_edge(50'000, edge) != hal::Status::kOk) break;
    driver.service();
    if (!driver.running()) break;
    Sample s;
    tamper.action = 0;
    const ReadResult r = driver.read(s, edge);
    if (r == ReadResult::kBusError || r == ReadResult::kNotRunning) continue;
    if (tamper.action == 1) check(r == ReadResult::kCrcError);
    if (tamper.action == 2) {
      const bool spi_failure = (tamper.sent[burst::kDiag] & diag::kSpiFailure) != 0;
      check((r == ReadResult::kSpiFailure) == spi_failure);
    }
    if (r == ReadResult::kOk || r == ReadResult::kDiagError) {
      check(tamper.action != 1);
      uint16_t data[burst::kDataWords];
      std::memcpy(data, tamper.sent + burst::kGyro, sizeof data);
      Sample want;
      convert_burst(data, want);
      check(same_sample(s, want) && s.diag_stat == tamper.sent[burst::kDiag] && bounded(s));
      check((r == ReadResult::kDiagError) == ((s.diag_stat & diag::kErrorMask) != 0));
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const Bytes in{data + 1, size - 1};
  switch (data[0] % 3) {
    case 0: raw_mode(in); break;
    case 1: burst_mode(in); break;
    default: recipe_mode(in); break;
  }
  return 0;
}
