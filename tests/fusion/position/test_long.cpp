// The DAD-KF over a 24-hour simulated run: 17,694,720 ticks at 204.8 Hz of
// the synthetic rig (sweeping arm, hits every 10 min, md gaps every 5 min),
// replayed as fast as the host allows (~1.5-2 min per mode). The covariance
// must stay exactly symmetric and positive definite, the state finite, with
// no reset, and the positions on the rig.
//
// ctest label "long"; it runs only with PROBE_LONG_TESTS=1 (otherwise it is
// skipped, and test_position's DadKfLongRun.*Reduced covers 20 minutes):
//   PROBE_LONG_TESTS=1 ctest --test-dir build/host -L long
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cstdio>
#include <cstdlib>

#include "fusion/dadkf.hpp"
#include "helpers.hpp"

namespace {

using fusion::DadKf;

void run_day(DadKf::Mode mode) {
  const char* on = std::getenv("PROBE_LONG_TESTS");
  if (on == nullptr || std::string(on) != "1") GTEST_SKIP() << "set PROBE_LONG_TESTS=1 to run the 24-hour test";
  position_test::SyntheticRig rig(24);
  DadKf kf;
  DadKf::Settings s;
  s.mode = mode;
  ASSERT_EQ(kf.init(s), DadKf::Status::kOk);
  const uint64_t ticks = 24ull * 3600ull * 2048ull / 10ull;  // 17,694,720
  double worst = 1e300, max_err = 0.0;
  for (uint64_t k = 0; k < ticks; ++k) {
    kf.update(rig.next());
    if ((k & 0xFFFF) == 0 || k + 1 == ticks) {
      const DadKf::StateMat& P = kf.P();
      ASSERT_TRUE(P == P.transpose()) << "not symmetric at tick " << k;
      ASSERT_TRUE(P.allFinite() && kf.x().allFinite()) << k;
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 18, 18>> es(P.cast<double>(), Eigen::EigenvaluesOnly);
      const double me = es.eigenvalues()(0);
      ASSERT_GT(me, 0.0) << "not positive definite at tick " << k;
      worst = std::fmin(worst, me);
    }
    if (k > 4096 && (k & 0xFF) == 0) {
      const auto& o = kf.output();
      for (size_t j = 0; j < 3; ++j) {
        max_err = std::fmax(max_err, std::fabs(static_cast<double>(o.pos_a_ned_m[j]) - rig.pos_a()[j]));
      }
    }
  }
  std::printf("24 h, mode %d: smallest eigenvalue of P %.3e, max |position error| of A %.4f m, resets %u\n",
              static_cast<int>(mode), worst, max_err, kf.output().resets);
  EXPECT_EQ(kf.output().resets, 0u);
  EXPECT_LT(max_err, mode == DadKf::Mode::kMeasuredDepth ? 0.05 : 0.3);
}

TEST(DadKfDay, MeasuredDepthCovarianceStaysSpdFor24Hours) { run_day(DadKf::Mode::kMeasuredDepth); }
TEST(DadKfDay, AccelerometersCovarianceStaysSpdFor24Hours) { run_day(DadKf::Mode::kAccelerometers); }

}  // namespace
