// The board's chain (two register-level chips on one bus, their data-ready
// and reset lines, the ADIS16448 driver for each) fed once by
// fw_host::CsvSampleSource and once by PackSampleSource from the pack of the
// same CSV: the driver samples are identical.
#include <gtest/gtest.h>

#include <memory>

#include "adis16448/adis16448.hpp"
#include "fw_host/sim_board.hpp"
#include "hal/sim/adis16448_sim.hpp"
#include "hal/sim/clock.hpp"
#include "hal/sim/lines.hpp"
#include "pack_util.hpp"

namespace {

using namespace packtest;

struct Read {
  int unit = 0;
  adis16448::ReadResult result = adis16448::ReadResult::kNotRunning;
  adis16448::Sample s{};
};

// As fw_host::SimBoard wires it: power-on at -1.25 s, serial 0x0A00 + unit.
struct Chain {
  hal::sim::SimClock clock{kPowerOnNs};
  hal::sim::SimSpiBus bus{clock};
  std::unique_ptr<hal::sim::Adis16448Sim> chip[2];
  std::unique_ptr<hal::sim::SimDataReady> drdy[2];
  std::unique_ptr<hal::sim::SimResetLine> reset[2];
  std::unique_ptr<adis16448::Adis16448> driver[2];

  Chain(hal::sim::SampleSource& a, hal::sim::SampleSource& b) {
    hal::sim::SampleSource* src[2] = {&a, &b};
    for (int u = 0; u < 2; ++u) {
      hal::sim::Adis16448SimSettings s;
      s.power_on_ns = kPowerOnNs;
      s.serial_num = static_cast<uint16_t>(0x0A00 + u);
      chip[u] = std::make_unique<hal::sim::Adis16448Sim>(*src[u], s);
      bus.attach(static_cast<uint8_t>(u), chip[u].get());
      drdy[u] = std::make_unique<hal::sim::SimDataReady>(clock, *chip[u]);
      reset[u] = std::make_unique<hal::sim::SimResetLine>(clock, *chip[u]);
      driver[u] = std::make_unique<adis16448::Adis16448>(bus.device(static_cast<uint8_t>(u)), clock, reset[u].get());
    }
  }

  // Bring-up as ProbeLoop does it, then one burst of each unit per edge of
  // unit A until the source ends.
  std::vector<Read> run() {
    std::vector<Read> reads;
    for (auto& d : driver) d->start(0);
    const int64_t deadline = clock.now_ns() + 2'000'000'000;
    while (clock.now_ns() < deadline && !(driver[0]->running() && driver[1]->running())) {
      for (auto& d : driver) d->service();
      clock.delay_us(1000);
    }
    EXPECT_TRUE(driver[0]->running() && driver[1]->running());
    for (int i = 0; i < 100'000; ++i) {
      int64_t edge = 0;
      const hal::Status st = drdy[0]->wait_edge(9'766, edge);
      if (st == hal::Status::kEndOfStream) break;
      if (st != hal::Status::kOk) continue;
      for (int u = 0; u < 2; ++u) {
        driver[u]->service();
        Read r;
        r.unit = u;
        r.result = driver[u]->read(r.s, edge);
        reads.push_back(r);
      }
    }
    return reads;
  }
};

bool same(const adis16448::Sample& a, const adis16448::Sample& b) {
  bool eq = a.t_ns == b.t_ns && a.diag_stat == b.diag_stat &&
            std::memcmp(&a.baro_mbar, &b.baro_mbar, sizeof(float)) == 0 &&
            std::memcmp(&a.temp_c, &b.temp_c, sizeof(float)) == 0;
  eq = eq && std::memcmp(a.gyro_dps, b.gyro_dps, sizeof a.gyro_dps) == 0;
  eq = eq && std::memcmp(a.accel_g, b.accel_g, sizeof a.accel_g) == 0;
  return eq && std::memcmp(a.mag_mgauss, b.mag_mgauss, sizeof a.mag_mgauss) == 0;
}

TEST(SamplePackEndToEnd, DriverSamplesMatchTheCsvChain) {
  RowOptions o;
  o.n = 600;  // ~2.9 s
  const auto rows = via_csv(make_rows(o), temp("s.csv"));
  fw_host::CsvSampleSource csv_a(rows, 0), csv_b(rows, 1);
  Chain from_csv(csv_a, csv_b);
  const auto want = from_csv.run();

  MemoryReader mem(pack_bytes(rows, temp("s.psmp")));
  hal::sim::PackStream stream(mem);
  hal::sim::PackSampleSource pack_a(stream, 0), pack_b(stream, 1);
  Chain from_pack(pack_a, pack_b);
  const auto got = from_pack.run();

  ASSERT_GT(want.size(), 2 * rows.size());  // the pre-roll repeats row 0
  ASSERT_EQ(got.size(), want.size());
  size_t ok = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    ASSERT_EQ(got[i].unit, want[i].unit) << i;
    ASSERT_EQ(got[i].result, want[i].result) << i;
    ASSERT_TRUE(same(got[i].s, want[i].s)) << "read " << i << " t_ns " << want[i].s.t_ns;
    ok += want[i].result == adis16448::ReadResult::kOk ? 1 : 0;
  }
  EXPECT_GT(ok, 2 * rows.size());
  EXPECT_EQ(stream.misses(), 0u);
  EXPECT_EQ(stream.status(), hal::sim::PackStatus::kEnd);
  EXPECT_EQ(stream.rows_read(), rows.size());
  for (int u = 0; u < 2; ++u) {
    EXPECT_EQ(from_pack.chip[u]->violations().total(), 0u);
    EXPECT_EQ(from_pack.chip[u]->samples_produced(), from_csv.chip[u]->samples_produced());
    EXPECT_EQ(from_pack.chip[u]->exhausted(), from_csv.chip[u]->exhausted());
  }
  EXPECT_TRUE(from_pack.chip[0]->exhausted());  // the run ended on unit A's end of stream
  EXPECT_EQ(from_pack.clock.now_ns(), from_csv.clock.now_ns());
}

}  // namespace
