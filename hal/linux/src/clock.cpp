#include "hal/linux/clock.hpp"

#include <cerrno>
#include <ctime>

namespace hal::linux_io {

int64_t LinuxClock::now_ns() {
  struct timespec ts {};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void LinuxClock::delay_us(uint32_t us) {
  if (us == 0) return;
  struct timespec deadline {};
  ::clock_gettime(CLOCK_MONOTONIC, &deadline);
  const int64_t ns = static_cast<int64_t>(deadline.tv_nsec) + static_cast<int64_t>(us) * 1000;
  deadline.tv_sec += static_cast<time_t>(ns / 1'000'000'000);
  deadline.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  // clock_nanosleep returns the error number itself (it does not set errno).
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
}

}  // namespace hal::linux_io
