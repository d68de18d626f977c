// Record the firmware's HAL traffic on the simulated board, replay it: the
// replay gives identical output, and a changed driver sequence is caught.
#include <gtest/gtest.h>

#include <memory>

#include "hal/trace/recorder.hpp"
#include "hal/trace/replay.hpp"
#include "test_util.hpp"

namespace {

struct Recorded {
  std::string trace;  ///< path of the trace file
  std::vector<firmware::Tick> ticks;
};

Recorded record(const std::vector<probe::SampleRow>& rows, const std::string& name) {
  Recorded out;
  out.trace = ::testing::TempDir() + name;
  fw_host::SimBoard board(rows);
  hal::trace::TraceRecorder rec(board.clock());
  hal::trace::TraceError err;
  hal::trace::TraceHeader header;
  header.producer = "test";
  EXPECT_TRUE(rec.open(out.trace, header, err)) << err.message;
  hal::trace::RecordingSpiDevice spi_a(*board.ports(0).spi, rec), spi_b(*board.ports(1).spi, rec);
  hal::trace::RecordingDataReady dr_a(*board.data_ready(0), 0, rec), dr_b(*board.data_ready(1), 1, rec);
  hal::trace::RecordingOutputLine rs_a(*board.reset(0), 0, rec), rs_b(*board.reset(1), 1, rec);
  firmware::ProbeLoop loop(board.clock(), {&spi_a, &dr_a, &rs_a}, {&spi_b, &dr_b, &rs_b});
  fw_host::RunOptions opt;
  opt.stop_after_t_s = rows.back().t_s + 2.0;
  fw_host::run_loop(loop, board.clock(), opt, [&](const firmware::Tick& t) { out.ticks.push_back(t); });
  EXPECT_TRUE(rec.close(err)) << err.message;
  return out;
}

struct Replayed {
  std::vector<firmware::Tick> ticks;
  bool diverged = false;
  std::string message;
  bool finished = false;
};

Replayed replay(const std::string& trace, const firmware::LoopSettings& settings) {
  Replayed out;
  hal::trace::ReplayBus bus;
  hal::trace::TraceError err;
  EXPECT_TRUE(bus.open(trace, err)) << err.message;
  firmware::ProbeLoop loop(bus.clock(), {&bus.device(0), &bus.data_ready(0), &bus.output_line(0)},
                           {&bus.device(1), &bus.data_ready(1), &bus.output_line(1)}, settings);
  fw_host::RunOptions opt;
  fw_host::run_loop(loop, bus.clock(), opt, [&](const firmware::Tick& t) { out.ticks.push_back(t); });
  out.diverged = bus.diverged();
  if (out.diverged) out.message = bus.divergence()->message();
  out.finished = bus.finished();
  return out;
}

bool same_sample(const adis16448::Sample& a, const adis16448::Sample& b) {
  for (int k = 0; k < 3; ++k) {
    if (a.gyro_dps[k] != b.gyro_dps[k] || a.accel_g[k] != b.accel_g[k] ||
        a.mag_mgauss[k] != b.mag_mgauss[k]) {
      return false;
    }
  }
  return a.t_ns == b.t_ns && a.temp_c == b.temp_c && a.baro_mbar == b.baro_mbar &&
         a.diag_stat == b.diag_stat;
}

TEST(RecordReplay, ReplayGivesIdenticalOutput) {
  const auto rows = test_util::random_rows(1500, 31, 300.0, 3.0, 600.0);
  const Recorded rec = record(rows, "rr_identical.trc");
  ASSERT_EQ(rec.ticks.size(), rows.size());
  const Replayed rep = replay(rec.trace, {});
  EXPECT_FALSE(rep.diverged) << rep.message;
  EXPECT_TRUE(rep.finished);
  ASSERT_EQ(rep.ticks.size(), rec.ticks.size());
  for (size_t i = 0; i < rec.ticks.size(); ++i) {
    for (int u = 0; u < 2; ++u) {
      ASSERT_EQ(rep.ticks[i].valid[u], rec.ticks[i].valid[u]) << i;
      ASSERT_TRUE(same_sample(rep.ticks[i].sample[u], rec.ticks[i].sample[u])) << "tick " << i;
    }
  }
}

TEST(RecordReplay, ChangedDriverSequenceIsDetected) {
  const auto rows = test_util::random_rows(600, 32, 300.0, 3.0, 600.0);
  const Recorded rec = record(rows, "rr_changed.trc");
  // The same firmware with the round-robin register check every 10 samples
  // instead of 20: its SPI sequence differs from the recorded one.
  firmware::LoopSettings changed;
  changed.driver.config_check_every = 10;
  const Replayed rep = replay(rec.trace, changed);
  EXPECT_TRUE(rep.diverged);
  EXPECT_NE(rep.message.find("replay diverged at record"), std::string::npos) << rep.message;
  EXPECT_LT(rep.ticks.size(), rows.size());
  // A slower burst clock is a changed sequence too.
  firmware::LoopSettings slower;
  slower.driver.burst_sclk_hz = 500'000;
  EXPECT_TRUE(replay(rec.trace, slower).diverged);
}

}  // namespace
