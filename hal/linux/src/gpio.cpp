#include "hal/linux/gpio.hpp"

#include <cerrno>

#include "hal/linux/sys.hpp"

namespace hal::linux_io {

LinuxDataReady::LinuxDataReady(std::unique_ptr<GpioEventLine> line, hal::Clock& clock, std::string name,
                               int64_t nominal_period_ns)
    : line_(std::move(line)), clock_(clock), name_(std::move(name)), period_ns_(nominal_period_ns) {}

int64_t LinuxDataReady::checked_ts(int64_t ts_ns) {
  const int64_t now = clock_.now_ns();
  // See the header: an event cannot be stamped after we read it, and we read
  // it within scheduling latency; 1 s of slack covers a badly loaded board.
  if (ts_ns > now + 1'000'000 || ts_ns < now - 1'000'000'000) {
    ++counters_.timestamp_fallbacks;
    return now;
  }
  return ts_ns;
}

void LinuxDataReady::account(int64_t ts_ns) {
  if (have_last_ && period_ns_ > 0) {
    const int64_t interval = ts_ns - last_ts_;
    if (interval * 2 > period_ns_ * 3) {
      const int64_t periods = (interval + period_ns_ / 2) / period_ns_;
      if (periods > 1) counters_.missed_edges += static_cast<uint32_t>(periods - 1);
    }
  }
  last_ts_ = ts_ns;
  have_last_ = true;
}

bool LinuxDataReady::drain() {
  GpioEdgeEvent ev[kKernelQueueDepth];
  for (;;) {
    const int r = line_->wait(0);
    if (r == 0) return true;
    if (r < 0) {
      if (errno == EINTR) continue;
      last_errno_ = errno;
      ++counters_.errors;
      return false;
    }
    const int n = line_->read(ev, kKernelQueueDepth);
    if (n < 0) {
      last_errno_ = errno;
      ++counters_.errors;
      return false;
    }
    if (static_cast<unsigned>(n) >= kKernelQueueDepth) ++counters_.queue_full;
    for (int i = 0; i < n; ++i) {
      if (!ev[i].rising) continue;
      ++counters_.stale_edges;
      account(checked_ts(ev[i].ts_ns));
    }
  }
}

hal::Status LinuxDataReady::wait_edge(uint32_t timeout_us, int64_t& edge_ns) {
  if (!drain()) return hal::Status::kIoError;
  const int64_t deadline = clock_.now_ns() + static_cast<int64_t>(timeout_us) * 1000;
  GpioEdgeEvent ev[kKernelQueueDepth];
  for (;;) {
    const int64_t left = deadline - clock_.now_ns();
    if (left <= 0) {
      ++counters_.timeouts;
      return hal::Status::kTimeout;
    }
    const int r = line_->wait(left);
    if (r == 0) {
      ++counters_.timeouts;
      return hal::Status::kTimeout;
    }
    if (r < 0) {
      if (errno == EINTR) continue;  // a signal: wait again for what is left
      last_errno_ = errno;
      ++counters_.errors;
      return hal::Status::kIoError;
    }
    const int n = line_->read(ev, kKernelQueueDepth);
    if (n < 0) {
      last_errno_ = errno;
      ++counters_.errors;
      return hal::Status::kIoError;
    }
    bool found = false;
    for (int i = 0; i < n; ++i) {
      if (!ev[i].rising) continue;
      const int64_t ts = checked_ts(ev[i].ts_ns);
      account(ts);
      if (!found) {
        // The first new edge is "the next one"; any later ones in the same
        // read came before we could return: they are stale by the next call.
        edge_ns = ts;
        found = true;
      } else {
        ++counters_.stale_edges;
      }
    }
    if (found) {
      ++counters_.edges;
      last_errno_ = 0;
      return hal::Status::kOk;
    }
  }
}

hal::Status LinuxOutputLine::set(bool active) {
  if (line_->set_value(level(active, active_low_)) < 0) {
    last_errno_ = errno;
    return hal::Status::kIoError;
  }
  active_ = active;
  return hal::Status::kOk;
}

namespace {
std::string line_name(const std::string& chip_name, unsigned offset) {
  return chip_name + " line " + std::to_string(offset);
}
}  // namespace

std::unique_ptr<LinuxDataReady> open_data_ready(GpioChip& chip, const std::string& chip_name, unsigned offset,
                                                hal::Clock& clock, std::string& err, int64_t nominal_period_ns) {
  auto line = chip.request_rising_edge(offset, "probe-drdy");
  if (!line) {
    err = line_name(chip_name, offset) + ": " + errno_text(errno);
    return nullptr;
  }
  return std::make_unique<LinuxDataReady>(std::move(line), clock, line_name(chip_name, offset), nominal_period_ns);
}

std::unique_ptr<LinuxOutputLine> open_output_line(GpioChip& chip, const std::string& chip_name, unsigned offset,
                                                  const char* consumer, bool active_low, std::string& err) {
  auto line = chip.request_output(offset, consumer, LinuxOutputLine::level(false, active_low));
  if (!line) {
    err = line_name(chip_name, offset) + ": " + errno_text(errno);
    return nullptr;
  }
  return std::make_unique<LinuxOutputLine>(std::move(line), active_low, line_name(chip_name, offset));
}

}  // namespace hal::linux_io
