// A unit that is absent, dies or glitches: reported, counted, and the loop
// goes on with the other.
#include <gtest/gtest.h>

#include "test_util.hpp"

namespace {

TEST(Degrade, AbsentUnitBRunsSingleImu) {
  const auto rows = test_util::random_rows(400, 21, 100.0, 2.0, 500.0, /*with_b=*/false);
  const auto run = test_util::run_rows(rows);
  ASSERT_EQ(run.ticks.size(), rows.size());
  EXPECT_EQ(run.report.units_up_at_start, 1);
  EXPECT_EQ(run.report.unit[1].state, adis16448::State::kFailed);
  EXPECT_NE(run.report.unit[1].last_error.find("no answer"), std::string::npos)
      << run.report.unit[1].last_error;
  for (const auto& t : run.ticks) {
    EXPECT_TRUE(t.valid[0]);
    EXPECT_FALSE(t.valid[1]);
    EXPECT_TRUE(t.single_imu);
  }
  ASSERT_FALSE(run.report.events.empty());
  bool reported = false;
  for (const auto& e : run.report.events) reported |= e.find("IMU B FAILED") != std::string::npos;
  EXPECT_TRUE(reported);
}

TEST(Degrade, UnitADiesMidRunAndBTakesOverPacing) {
  const auto rows = test_util::random_rows(2048, 22, 100.0, 2.0, 500.0);
  const auto run = test_util::run_rows(rows, [](fw_host::SimBoard& board, const firmware::Tick& t) {
    if (t.t_ns > 3'000'000'000) board.chip(0)->faults().dead = true;
  });
  // B paces the loop from the first missed edge of A: one watchdog period
  // (two sample periods) is the only gap.
  ASSERT_GE(run.ticks.size(), rows.size() - 1);
  size_t b_valid_after = 0, a_valid_after = 0;
  for (const auto& t : run.ticks) {
    if (t.t_ns < 4'000'000'000) continue;
    b_valid_after += t.valid[1];
    a_valid_after += t.valid[0];
  }
  EXPECT_EQ(a_valid_after, 0u);
  EXPECT_GT(b_valid_after, 1000u);
  EXPECT_GT(run.report.ticks_single_imu, 1000u);
  EXPECT_EQ(run.report.unit[0].counters.unit_failures, 1u);
  EXPECT_EQ(run.report.unit[1].state, adis16448::State::kRunning);
  EXPECT_EQ(run.report.unit[1].counters.crc_errors, 0u);
}

TEST(Degrade, TransientCrcBurstIsCountedAndRecovered) {
  const auto rows = test_util::random_rows(1024, 23, 100.0, 2.0, 500.0);
  bool injected = false;
  const auto run = test_util::run_rows(rows, [&](fw_host::SimBoard& board, const firmware::Tick& t) {
    if (!injected && t.t_ns > 1'000'000'000) {
      board.chip(1)->faults().bad_crc_next_bursts = 5;
      injected = true;
    }
  });
  EXPECT_EQ(run.report.unit[1].counters.crc_errors, 5u);
  EXPECT_EQ(run.report.unit[1].counters.reinits, 0u);
  size_t b_missing = 0;
  for (const auto& t : run.ticks) b_missing += !t.valid[1];
  EXPECT_EQ(b_missing, 5u);  // exactly the corrupted samples are dropped
}

TEST(Degrade, BothUnitsDeadStillEnds) {
  const auto rows = test_util::random_rows(200, 24, 10.0, 1.0, 100.0);
  fw_host::SimBoard board(rows);
  board.chip(0)->faults().dead = true;
  board.chip(1)->faults().dead = true;
  firmware::ProbeLoop loop(board.clock(), board.ports(0), board.ports(1));
  fw_host::RunOptions opt;
  opt.stop_after_t_s = rows.back().t_s + 2.0;
  size_t n = 0;
  const auto report = fw_host::run_loop(loop, board.clock(), opt, [&](const firmware::Tick&) { ++n; });
  EXPECT_EQ(report.units_up_at_start, 0);
  EXPECT_EQ(report.unit[0].state, adis16448::State::kFailed);
  EXPECT_EQ(report.unit[1].state, adis16448::State::kFailed);
  EXPECT_NE(report.end, hal::Status::kOk);
}

}  // namespace
