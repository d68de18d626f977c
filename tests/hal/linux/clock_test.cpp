// LinuxClock on the real CLOCK_MONOTONIC, including signals during a delay.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/time.h>

#include <ctime>

#include "hal/linux/clock.hpp"

namespace {
volatile sig_atomic_t g_alarms = 0;
void on_alarm(int) { g_alarms = g_alarms + 1; }
}  // namespace

TEST(LinuxClock, NowIsMonotonicNanoseconds) {
  hal::linux_io::LinuxClock c;
  struct timespec ts {};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  const int64_t ref = static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  const int64_t a = c.now_ns();
  const int64_t b = c.now_ns();
  EXPECT_LE(a, b);
  EXPECT_GE(a, ref);
  EXPECT_LT(a - ref, 1'000'000'000);  // same clock as the GPIO event stamps
}

TEST(LinuxClock, DelayWaitsAtLeastTheTime) {
  hal::linux_io::LinuxClock c;
  const int64_t t0 = c.now_ns();
  c.delay_us(2'000);
  EXPECT_GE(c.now_ns() - t0, 2'000'000);
  c.delay_us(0);
}

TEST(LinuxClock, DelaySurvivesSignals) {
  struct sigaction sa {};
  sa.sa_handler = on_alarm;  // no SA_RESTART: clock_nanosleep returns EINTR
  struct sigaction old {};
  ASSERT_EQ(::sigaction(SIGALRM, &sa, &old), 0);
  struct itimerval it {};
  it.it_interval.tv_usec = 1'000;
  it.it_value.tv_usec = 1'000;
  ASSERT_EQ(::setitimer(ITIMER_REAL, &it, nullptr), 0);
  hal::linux_io::LinuxClock c;
  g_alarms = 0;
  const int64_t t0 = c.now_ns();
  c.delay_us(20'000);
  const int64_t dt = c.now_ns() - t0;
  struct itimerval off {};
  ::setitimer(ITIMER_REAL, &off, nullptr);
  ::sigaction(SIGALRM, &old, nullptr);
  EXPECT_GE(dt, 20'000'000);
  EXPECT_GT(g_alarms, 0) << "no signal arrived during the delay: the test proved nothing";
}
