// The ADIS16448 driver against the register-level simulated chip.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <cstring>
#include <string>

#include "adis16448/adis16448.hpp"
#include "hal/sim/adis16448_sim.hpp"
#include "hal/sim/clock.hpp"
#include "hal/sim/lines.hpp"
#include "hal/sim/sample.hpp"

namespace {

using adis16448::Adis16448;
using adis16448::Event;
using adis16448::ReadResult;
using adis16448::State;

constexpr int64_t kPowerOnNs = -1'250'000'000;

// A fixed physical state, so decoded values can be checked exactly.
class FixedSource final : public hal::sim::SampleSource {
 public:
  hal::sim::PhysicalSample s;
  int64_t calls = 0;
  bool sample_at(int64_t, hal::sim::PhysicalSample& out) override {
    ++calls;
    out = s;
    // Every gyro and accelerometer channel moves by one LSB each sample, as
    // a real chip's noise does (a channel holding its value means frozen).
    const float odd = static_cast<float>(calls % 2);
    for (int k = 0; k < 3; ++k) {
      out.gyro_dps[k] = s.gyro_dps[k] + odd * 0.04f;
      out.accel_g[k] = s.accel_g[k] + odd / 1200.0f;
    }
    return true;
  }
};

struct Rig {
  FixedSource source;
  hal::sim::SimClock clock{kPowerOnNs};
  hal::sim::Adis16448Sim chip;
  hal::sim::SimSpiBus bus{clock};
  hal::sim::SimDataReady drdy{clock, chip};
  hal::sim::SimResetLine reset{clock, chip};
  Adis16448 driver;

  explicit Rig(const adis16448::Settings& s = {}, bool with_reset_line = true)
      : chip(source, make_settings()),
        driver(bus.device(0), clock, with_reset_line ? &reset : nullptr, s) {
    bus.attach(0, &chip);
    source.s.gyro_dps[0] = 1.0f;
    source.s.gyro_dps[1] = -2.0f;
    source.s.gyro_dps[2] = 3.52f;
    source.s.accel_g[0] = 0.25f;
    source.s.accel_g[1] = -0.5f;
    source.s.accel_g[2] = 0.8f;
    source.s.mag_mgauss[0] = 150.0f;
    source.s.mag_mgauss[1] = -40.0f;
    source.s.mag_mgauss[2] = 520.0f;
    source.s.baro_mbar = 989.0f;
    source.s.temp_c = 20.07f;
  }
  static hal::sim::Adis16448SimSettings make_settings() {
    hal::sim::Adis16448SimSettings s;
    s.power_on_ns = kPowerOnNs;
    return s;
  }
  // Service the driver with 1 ms steps until it settles or `max_s` passes.
  void settle(double max_s = 3.0) {
    const int64_t end = clock.now_ns() + static_cast<int64_t>(max_s * 1e9);
    while (clock.now_ns() < end && !driver.running() && driver.state() != State::kFailed) {
      driver.service();
      clock.delay_us(1000);
    }
  }
  // Service for a while regardless of state (retries happen in here).
  void service_for(double s) {
    const int64_t end = clock.now_ns() + static_cast<int64_t>(s * 1e9);
    while (clock.now_ns() < end) {
      driver.service();
      clock.delay_us(1000);
    }
  }
  ReadResult read_next(adis16448::Sample& out) {
    int64_t edge = 0;
    EXPECT_EQ(drdy.wait_edge(50'000, edge), hal::Status::kOk);  // ≥ 2 periods even at D = 4
    driver.service();
    return driver.read(out, edge);
  }
};

TEST(Driver, BringsUpWithinTheDatasheetTimesAndWithoutProtocolViolations) {
  Rig rig;
  rig.driver.start();
  const int64_t t0 = rig.clock.now_ns();
  rig.settle();
  ASSERT_EQ(rig.driver.state(), State::kRunning) << rig.driver.last_error();
  // Power-on 205 ms + RST 10 ms + recovery 90 ms + self-test 45 ms at least.
  const double took_ms = static_cast<double>(rig.clock.now_ns() - t0) * 1e-6;
  EXPECT_GE(took_ms, 205.0 + 10.0 + 90.0 + 45.0);
  EXPECT_LT(took_ms, 500.0);
  EXPECT_EQ(rig.chip.violations().total(), 0u);
  EXPECT_EQ(rig.driver.take_event(), Event::kUp);
  EXPECT_EQ(rig.driver.take_event(), Event::kNone);
}

TEST(Driver, ConfigurationIsWrittenAndReadsBack) {
  Rig rig;
  rig.driver.start();
  rig.settle();
  ASSERT_TRUE(rig.driver.running());
  EXPECT_EQ(rig.chip.peek(adis16448::reg::SMPL_PRD), 0x0201);
  EXPECT_EQ(rig.chip.peek(adis16448::reg::MSC_CTRL), 0x0016);
  EXPECT_EQ(rig.chip.peek(adis16448::reg::SENS_AVG), 0x0402);
  // And the table the driver re-checks says the same.
  const auto* t = rig.driver.config_table();
  EXPECT_EQ(t[0].reg, adis16448::reg::SMPL_PRD);
  EXPECT_EQ(t[0].set, 0x0201);
  EXPECT_EQ(t[1].set, 0x0016);
  // Data-ready now runs at 204.8 Hz.
  int64_t e1 = 0, e2 = 0;
  ASSERT_EQ(rig.drdy.wait_edge(10'000, e1), hal::Status::kOk);
  ASSERT_EQ(rig.drdy.wait_edge(10'000, e2), hal::Status::kOk);
  EXPECT_NEAR(static_cast<double>(e2 - e1), 1e9 / 204.8, 1.0);
}

TEST(Driver, SoftwareResetWhenNoResetLine) {
  Rig rig({}, /*with_reset_line=*/false);
  rig.driver.start();
  rig.settle();
  EXPECT_TRUE(rig.driver.running()) << rig.driver.last_error();
  EXPECT_EQ(rig.chip.violations().total(), 0u);
}

TEST(Driver, BurstDecodesWithinOneLsb) {
  Rig rig;
  rig.driver.start();
  rig.settle();
  adis16448::Sample s;
  ASSERT_EQ(rig.read_next(s), ReadResult::kOk);
  // The gyro and accelerometer channels alternate by one LSB: accept either.
  EXPECT_NEAR(s.gyro_dps[0], 1.02f, 0.021f + 0.04f / 2);
  EXPECT_NEAR(s.gyro_dps[1], -1.98f, 0.021f + 0.04f / 2);
  EXPECT_NEAR(s.gyro_dps[2], 3.54f, 0.021f + 0.04f / 2);
  EXPECT_NEAR(s.accel_g[0], 0.25f, 1.5f / 1200.0f);
  EXPECT_NEAR(s.accel_g[1], -0.5f, 1.5f / 1200.0f);
  EXPECT_NEAR(s.accel_g[2], 0.8f, 1.5f / 1200.0f);
  EXPECT_NEAR(s.mag_mgauss[0], 150.0f, 0.072f);
  EXPECT_NEAR(s.mag_mgauss[1], -40.0f, 0.072f);
  EXPECT_NEAR(s.mag_mgauss[2], 520.0f, 0.072f);
  EXPECT_NEAR(s.baro_mbar, 989.0f, 0.011f);
  EXPECT_NEAR(s.temp_c, 20.07f, 0.037f);
  EXPECT_EQ(rig.driver.counters().samples_ok, 1u);
}

TEST(Driver, ConvertsAdiExampleFrame) {
  // ADI's published burst (adis16448.md): accel ~1 g, |B| ~0.45 G, 989 mbar, 20.1 C.
  const uint16_t w[11] = {0x000F, 0xFFF8, 0x000A, 0xFE41, 0xFFCC, 0x0456,
                          0x0227, 0xFDA3, 0xF412, 0xC13C, 0xFF6C};
  adis16448::Sample s;
  adis16448::convert_burst(w, s);
  EXPECT_FLOAT_EQ(s.gyro_dps[0], 15 * 0.04f);
  EXPECT_FLOAT_EQ(s.gyro_dps[1], -8 * 0.04f);
  const float a = std::sqrt(s.accel_g[0] * s.accel_g[0] + s.accel_g[1] * s.accel_g[1] +
                            s.accel_g[2] * s.accel_g[2]);
  EXPECT_NEAR(a, 1.0f, 0.02f);
  const float b = std::sqrt(s.mag_mgauss[0] * s.mag_mgauss[0] + s.mag_mgauss[1] * s.mag_mgauss[1] +
                            s.mag_mgauss[2] * s.mag_mgauss[2]);
  EXPECT_NEAR(b, 450.0f, 15.0f);
  EXPECT_NEAR(s.baro_mbar, 989.36f, 0.01f);  // unsigned: 0xC13C = 49468 × 0.02
  EXPECT_NEAR(s.temp_c, 20.07f, 0.01f);    // 0xFF6C = −148 LSB
}

TEST(BurstCrc, NibbleTableEqualsTheBitwiseDefinition) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> word(0, 0xFFFF);
  std::array<uint16_t, adis16448::burst::kDataWords> w{};
  for (int trial = 0; trial < 20000; ++trial) {
    for (auto& x : w) x = static_cast<uint16_t>(word(rng));
    if (trial == 0) w.fill(0x0000);
    if (trial == 1) w.fill(0xFFFF);
    const size_t n = 1 + static_cast<size_t>(trial) % w.size();  // every length, not only 11
    ASSERT_EQ(adis16448::burst_crc(w.data(), n), adis16448::burst_crc_bitwise(w.data(), n)) << "trial " << trial;
  }
}

TEST(Driver, InjectedCrcErrorsAreCountedAndSamplesDropped) {
  Rig rig;
  rig.driver.start();
  rig.settle();
  rig.chip.faults().bad_crc_next_bursts = 3;
  adis16448::Sample s;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(rig.read_next(s), ReadResult::kCrcError);
  EXPECT_EQ(rig.read_next(s), ReadResult::kOk);
  EXPECT_EQ(rig.driver.counters().crc_errors, 3u);
  EXPECT_TRUE(rig.driver.running());  // three glitches are below the leaky limit
  rig.chip.faults().corrupt_next_bursts = 2;
  for (int i = 0; i < 2; ++i) EXPECT_EQ(rig.read_next(s), ReadResult::kCrcError);
  EXPECT_EQ(rig.driver.counters().crc_errors, 5u);
  EXPECT_EQ(rig.driver.counters().reinits, 0u);
}

TEST(Driver, DiagErrorIsFlaggedButSampleKept) {
  Rig rig;
  rig.driver.start();
  rig.settle();
  rig.chip.faults().force_diag = adis16448::diag::kFlashChecksum;
  adis16448::Sample s;
  EXPECT_EQ(rig.read_next(s), ReadResult::kDiagError);
  EXPECT_TRUE(rig.driver.flags().diag_error);
  EXPECT_TRUE(s.diag_stat & adis16448::diag::kFlashChecksum);
  EXPECT_EQ(rig.driver.counters().diag_errors, 1u);
  rig.chip.faults().force_diag = 0;
  EXPECT_EQ(rig.read_next(s), ReadResult::kOk);
  EXPECT_FALSE(rig.driver.flags().diag_error);
}

TEST(Driver, SpiFailureBitDropsTheSample) {
  Rig rig;
  rig.driver.start();
  rig.settle();
  rig.chip.faults().force_diag = adis16448::diag::kSpiFailure;
  adis16448::Sample s;
  EXPECT_EQ(rig.read_next(s), ReadResult::kSpiFailure);
  EXPECT_EQ(rig.driver.counters().spi_failures, 1u);
}

TEST(Driver, DeadUnitFailsWithAClearMessage) {
  Rig rig;
  rig.chip.faults().dead = true;
  rig.driver.start();
  rig.settle();
  EXPECT_EQ(rig.driver.state(), State::kFailed);
  EXPECT_NE(std::strstr(rig.driver.last_error(), "no answer"), nullptr) << rig.driver.last_error();
  EXPECT_EQ(rig.driver.counters().prod_id_mismatches, 3u);
  EXPECT_EQ(rig.driver.counters().unit_failures, 1u);
  EXPECT_EQ(rig.driver.take_event(), Event::kFailed);
  adis16448::Sample s;
  EXPECT_EQ(rig.driver.read(s, 0), ReadResult::kNotRunning);
}

TEST(Driver, WrongProductIdIsReported) {
  Rig rig;
  rig.chip.faults().prod_id = 0x4041;
  rig.driver.start();
  rig.settle();
  EXPECT_EQ(rig.driver.state(), State::kFailed);
  EXPECT_STREQ(rig.driver.last_error(), "PROD_ID 0x4041, expected 0x4040: wrong part");
}

TEST(Driver, SelfTestFailureBlocksThenRetrySucceeds) {
  Rig rig;
  rig.chip.faults().self_test_fails = true;  // consumed by the first self-test
  rig.driver.start();
  rig.settle();
  EXPECT_TRUE(rig.driver.running()) << rig.driver.last_error();
  EXPECT_EQ(rig.driver.counters().self_test_failures, 1u);
  EXPECT_EQ(rig.driver.counters().bringup_failures, 1u);
}

TEST(Driver, SelfTestFailureNamesTheFailingSensors) {
  adis16448::Settings st;
  st.max_bringup_attempts = 1;  // stop at the first failure to read its text
  Rig rig(st);
  rig.chip.faults().self_test_fails = true;
  rig.driver.start();
  rig.settle();
  ASSERT_EQ(rig.driver.state(), State::kFailed);
  const std::string e = rig.driver.last_error();
  EXPECT_EQ(e.rfind("self-test failed: DIAG_STAT 0x", 0), 0u) << e;
  EXPECT_NE(e.find("gyro self-test"), std::string::npos) << e;
  EXPECT_NE(e.find("accel self-test"), std::string::npos) << e;
}

TEST(Driver, DescribesDiagStat) {
  char buf[128];
  EXPECT_STREQ(adis16448::describe_diag(0, buf, sizeof buf), "no error");
  EXPECT_STREQ(adis16448::describe_diag(adis16448::diag::kNewMagBaro, buf, sizeof buf), "no error");
  EXPECT_STREQ(adis16448::describe_diag(adis16448::diag::kSpiFailure | adis16448::diag::kMagTest, buf, sizeof buf),
               "spi failure, mag test");
  char tiny[6];
  EXPECT_STREQ(adis16448::describe_diag(0xFFFF, tiny, sizeof tiny), "z-acc");  // cut, terminated
}

TEST(Driver, RecoversAfterATransientDeadPeriod) {
  Rig rig;
  rig.driver.start();
  rig.settle();
  ASSERT_TRUE(rig.driver.running());
  (void)rig.driver.take_event();
  rig.chip.faults().dead = true;
  adis16448::Sample s;
  // Dead: every burst is zeros with a wrong CRC; the leaky counter forces a
  // re-init, bring-up fails, and the unit is marked failed.
  for (int i = 0; i < 50 && rig.driver.running(); ++i) {
    rig.clock.delay_us(4883);
    rig.driver.read(s, rig.clock.now_ns());
  }
  EXPECT_FALSE(rig.driver.running());
  EXPECT_GE(rig.driver.counters().reinits, 1u);
  rig.settle();
  EXPECT_EQ(rig.driver.state(), State::kFailed);
  rig.chip.faults().dead = false;  // the fault clears
  rig.service_for(6.0);            // retry after failed_retry_us (5 s)
  EXPECT_TRUE(rig.driver.running()) << rig.driver.last_error();
  EXPECT_EQ(rig.driver.counters().recoveries, 1u);
  bool saw_failed = false, saw_recovered = false;
  for (Event e = rig.driver.take_event(); e != Event::kNone; e = rig.driver.take_event()) {
    saw_failed |= e == Event::kFailed;
    saw_recovered |= e == Event::kRecovered;
  }
  // kFailed was posted first; kRecovered replaces it once back up.
  EXPECT_TRUE(saw_recovered);
  (void)saw_failed;
  EXPECT_EQ(rig.read_next(s), ReadResult::kOk);
}

TEST(Driver, FrozenOutputIsWithheldThenStuckUntilItMovesAgain) {
  // The registers freeze: from the frozen_samples-th repeat the samples are
  // withheld, at stuck_samples the unit is stuck and re-initialised; it
  // comes back up (its registers answer) but its samples stay withheld
  // until every channel has moved for moving_samples bursts in a row.
  adis16448::Settings st;
  Rig rig(st);
  rig.driver.start();
  rig.settle();
  adis16448::Sample s;
  for (int i = 0; i < 5; ++i) ASSERT_EQ(rig.read_next(s), ReadResult::kOk);
  rig.chip.faults().stuck = true;
  int ok = 0, frozen = 0;
  for (int i = 0; i < 60 && rig.driver.running(); ++i) {
    const ReadResult r = rig.read_next(s);
    ok += r == ReadResult::kOk;
    frozen += r == ReadResult::kFrozen;
  }
  EXPECT_FALSE(rig.driver.running());
  EXPECT_EQ(rig.driver.counters().stuck_events, 1u);
  EXPECT_TRUE(rig.driver.flags().stuck);
  // The registers freeze on the last good sample's values: with it, a
  // channel has held its value frozen_samples times at the (frozen_samples
  // - 1)-th frozen burst, the first withheld.
  EXPECT_EQ(ok, st.frozen_samples - 2);
  EXPECT_EQ(frozen, st.stuck_samples - st.frozen_samples + 1);
  // Still frozen after the re-initialisation: withheld, and stuck again.
  rig.settle();
  ASSERT_TRUE(rig.driver.running());
  for (int i = 0; i < 20 && rig.driver.running(); ++i) EXPECT_EQ(rig.read_next(s), ReadResult::kFrozen);
  EXPECT_TRUE(rig.driver.flags().stuck);
  // Moving again: withheld for moving_samples, then delivered.
  rig.chip.faults().stuck = false;
  rig.settle();
  ASSERT_TRUE(rig.driver.running());
  int withheld = 0;
  while (rig.read_next(s) == ReadResult::kFrozen && withheld < 100) ++withheld;
  EXPECT_EQ(withheld, st.moving_samples - 1);
  EXPECT_FALSE(rig.driver.flags().stuck);
  EXPECT_EQ(rig.read_next(s), ReadResult::kOk);
}

TEST(Driver, AUnitThatHasNotMovedIsNotJudgedFrozen) {
  // A replay's pre-roll or a noiseless simulation at rest repeats one
  // sample: until every channel has moved once, nothing is withheld.
  Rig rig;
  rig.driver.start();
  rig.settle();
  rig.chip.faults().stuck = true;  // frozen from the first sample on
  adis16448::Sample s;
  for (int i = 0; i < 100; ++i) ASSERT_EQ(rig.read_next(s), ReadResult::kOk) << i;
  EXPECT_EQ(rig.driver.counters().stuck_events, 0u);
}

TEST(Driver, AStuckUnitFailsAfterItsAttemptsAndIsRetriedWithABackoff) {
  adis16448::Settings st;
  Rig rig(st);
  rig.driver.start();
  rig.settle();
  adis16448::Sample s;
  for (int i = 0; i < 5; ++i) ASSERT_EQ(rig.read_next(s), ReadResult::kOk);
  rig.chip.faults().stuck = true;
  // Each attempt: up, frozen for stuck_samples, re-initialised.
  for (int attempt = 0; attempt < 3; ++attempt) {
    for (int i = 0; i < 100 && rig.driver.running(); ++i) rig.read_next(s);
    rig.settle();
  }
  ASSERT_EQ(rig.driver.state(), State::kFailed);
  EXPECT_EQ(rig.driver.counters().unit_failures, 1u);
  // The retries come after 5 s, then 10 s, then 20 s.
  int64_t last = rig.clock.now_ns();
  std::vector<double> waits_s;
  for (int k = 0; k < 3; ++k) {
    while (rig.driver.state() == State::kFailed) {
      rig.clock.advance_ns(10'000'000);
      rig.driver.service();
    }
    waits_s.push_back(static_cast<double>(rig.clock.now_ns() - last) * 1e-9);
    rig.settle();
    while (rig.driver.running()) rig.read_next(s);
    rig.settle();
    ASSERT_EQ(rig.driver.state(), State::kFailed) << k;
    last = rig.clock.now_ns();
  }
  ASSERT_EQ(waits_s.size(), 3u);
  EXPECT_NEAR(waits_s[0], 5.0, 0.05);
  EXPECT_NEAR(waits_s[1], 10.0, 0.05);
  EXPECT_NEAR(waits_s[2], 20.0, 0.05);
}

TEST(Driver, ClippedChannelsAreNotFrozen) {
  // A gyro held at its range limit reads a constant: clipped, not frozen.
  Rig rig;
  rig.driver.start();
  rig.settle();
  adis16448::Sample s;
  for (int i = 0; i < 10; ++i) ASSERT_EQ(rig.read_next(s), ReadResult::kOk) << i;
  rig.source.s.gyro_dps[0] = 1500.0f;
  for (int i = 0; i < 200; ++i) ASSERT_EQ(rig.read_next(s), ReadResult::kOk) << i;
  EXPECT_GT(s.gyro_dps[0], 999.0f);
  EXPECT_EQ(rig.driver.counters().stuck_events, 0u);
}

TEST(Driver, ConfigurationChangeWhileRunningIsDetected) {
  Rig rig;
  rig.driver.start();
  rig.settle();
  // Someone (a glitch, a brown-out) changes SMPL_PRD behind the driver's back.
  const uint16_t mosi[2] = {adis16448::cmd::write(adis16448::reg::SMPL_PRD + 1, 0x04),
                            adis16448::cmd::read(adis16448::reg::FLASH_CNT)};
  uint16_t miso[2] = {};
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = 2;
  t.clock_hz = 1'000'000;
  t.stall_us = 40;
  ASSERT_EQ(rig.bus.device(0).transfer(t), hal::Status::kOk);
  adis16448::Sample s;
  for (int i = 0; i < 100 && rig.driver.running(); ++i) rig.read_next(s);
  EXPECT_EQ(rig.driver.counters().config_mismatches, 1u);
  EXPECT_EQ(rig.driver.counters().reinits, 1u);
  rig.settle();
  EXPECT_TRUE(rig.driver.running());
  EXPECT_EQ(rig.chip.peek(adis16448::reg::SMPL_PRD), 0x0201);
}

TEST(Driver, DataReadyWatchdogForcesReinitialisation) {
  Rig rig;
  rig.driver.start();
  rig.settle();
  for (int i = 0; i < 7; ++i) rig.driver.note_drdy_timeout();
  EXPECT_TRUE(rig.driver.running());
  rig.driver.note_drdy_timeout();
  EXPECT_FALSE(rig.driver.running());
  EXPECT_EQ(rig.driver.counters().drdy_timeouts, 8u);
  EXPECT_STREQ(rig.driver.last_error(), "data-ready line silent");
}

TEST(Driver, LeakyCounterToleratesSparseErrors) {
  Rig rig;
  rig.driver.start();
  rig.settle();
  adis16448::Sample s;
  // One bad CRC every 5 samples for 200 samples: never re-initialises.
  for (int i = 0; i < 200; ++i) {
    if (i % 5 == 0) rig.chip.faults().bad_crc_next_bursts = 1;
    rig.read_next(s);
  }
  EXPECT_EQ(rig.driver.counters().crc_errors, 40u);
  EXPECT_EQ(rig.driver.counters().reinits, 0u);
  // Eleven in a row do.
  rig.chip.faults().bad_crc_next_bursts = 11;
  for (int i = 0; i < 11; ++i) rig.read_next(s);
  EXPECT_EQ(rig.driver.counters().reinits, 1u);
}

}  // namespace

TEST(Driver, AUnitThatFreezesWhileItIsReinitialisedIsStillJudged) {
  // A run of CRC errors fails the unit; its registers freeze while it is
  // down. Seen moving before, it is judged from its first sample after the
  // re-initialisation: withheld, then stuck, never fused as quiet input.
  adis16448::Settings st;
  Rig rig(st);
  rig.driver.start();
  rig.settle();
  adis16448::Sample s;
  for (int i = 0; i < 5; ++i) ASSERT_EQ(rig.read_next(s), ReadResult::kOk);
  rig.chip.faults().bad_crc_next_bursts = 1000;
  for (int i = 0; i < 1000 && rig.driver.running(); ++i) rig.read_next(s);
  ASSERT_FALSE(rig.driver.running());
  rig.chip.faults().bad_crc_next_bursts = 0;
  rig.chip.faults().stuck = true;
  rig.settle();
  ASSERT_TRUE(rig.driver.running());
  int ok = 0;
  for (int i = 0; i < 100 && rig.driver.running(); ++i) ok += rig.read_next(s) == ReadResult::kOk;
  EXPECT_LT(ok, st.frozen_samples);
  EXPECT_EQ(rig.driver.counters().stuck_events, 1u);
  EXPECT_TRUE(rig.driver.flags().stuck);
}
