// Sample CSV → simulated chip → driver → output rows: within one LSB inside
// the chip's ranges, saturated outside them, no row lost.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "adis16448/registers.hpp"
#include "test_util.hpp"

namespace {

namespace sc = adis16448::scale;

// Expected chip output for an input value: clamp to the range.
double clamp(double v, float range_f) {
  const double range = static_cast<double>(range_f);
  return std::max(-range, std::min(range, v));
}

void expect_unit_matches(const probe::UnitSample& in, const adis16448::Sample& out, size_t row) {
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(out.gyro_dps[k], clamp(in.gyro_dps[k], sc::kGyroRangeDps), 0.04) << "row " << row;
    EXPECT_NEAR(out.accel_g[k], clamp(in.accel_g[k], sc::kAcclRangeG), 0.000833) << "row " << row;
    EXPECT_NEAR(out.mag_mgauss[k], clamp(in.mag_mgauss[k], sc::kMagnRangeMgauss), 0.1429)
        << "row " << row;
  }
  EXPECT_NEAR(out.temp_c, in.temp_c, 0.07386) << "row " << row;
}

TEST(RoundTrip, InsideTheRangesEveryChannelIsWithinOneLsb) {
  const auto rows = test_util::random_rows(2048, 11, 990.0, 17.9, 1890.0);
  const auto run = test_util::run_rows(rows);
  ASSERT_EQ(run.ticks.size(), rows.size()) << "rows lost or added";
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& t = run.ticks[i];
    ASSERT_NEAR(static_cast<double>(t.t_ns) * 1e-9, rows[i].t_s, 1e-6) << "row " << i;
    ASSERT_TRUE(t.valid[0] && t.valid[1]) << "row " << i;
    expect_unit_matches(*rows[i].a, t.sample[0], i);
    expect_unit_matches(*rows[i].b, t.sample[1], i);
  }
  EXPECT_EQ(run.report.unit[0].violations, 0u);
  EXPECT_EQ(run.report.unit[1].violations, 0u);
  EXPECT_EQ(run.report.timing.overruns, 0u);
  EXPECT_EQ(run.report.end, hal::Status::kEndOfStream);
}

TEST(RoundTrip, OutsideTheRangesOutputsSaturate) {
  const auto rows = test_util::random_rows(1024, 12, 3000.0, 60.0, 6000.0);
  const auto run = test_util::run_rows(rows);
  ASSERT_EQ(run.ticks.size(), rows.size());
  size_t saturated = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    expect_unit_matches(*rows[i].a, run.ticks[i].sample[0], i);
    for (size_t k = 0; k < 3; ++k) {
      if (std::fabs(rows[i].a->gyro_dps[k]) > static_cast<double>(sc::kGyroRangeDps)) {
        ++saturated;
        EXPECT_NEAR(std::fabs(run.ticks[i].sample[0].gyro_dps[k]), static_cast<double>(sc::kGyroRangeDps), 0.04);
      }
    }
  }
  EXPECT_GT(saturated, 1000u);  // most gyro values were outside ±1000 °/s
}

TEST(RoundTrip, OutputFileReadsBackAsSamples) {
  // The --out format is the sample CSV: write the ticks and read them back.
  const auto rows = test_util::random_rows(300, 13, 500.0, 5.0, 600.0);
  const auto run = test_util::run_rows(rows);
  const std::string path = ::testing::TempDir() + "round_trip_out.csv";
  probe::SampleCsvWriter w;
  probe::CsvError err;
  ASSERT_TRUE(w.open(path, "", err)) << err.message;
  for (const auto& t : run.ticks) w.write(fw_host::to_row(t));
  ASSERT_TRUE(w.close(err)) << err.message;
  std::vector<probe::SampleRow> back;
  ASSERT_TRUE(probe::read_sample_csv(path, back, err)) << err.message;
  ASSERT_EQ(back.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    ASSERT_TRUE(back[i].a && back[i].b);
    EXPECT_NEAR(back[i].a->accel_g[2], rows[i].a->accel_g[2], 0.000833);
    EXPECT_NEAR(back[i].b->mag_mgauss[1], rows[i].b->mag_mgauss[1], 0.1429);
  }
}

}  // namespace
