// The only file that calls libgpiod (v1 API, 1.6: linux-hal.md §2). A port to
// libgpiod v2 rewrites this file against gpio_chip.hpp and nothing else:
// v2 opens chips by path only, requests lines through line_settings /
// line_config / request_config, and reads events into an edge_event_buffer.
#include <gpiod.h>

#include <cerrno>
#include <ctime>

#include "hal/linux/gpio_chip.hpp"

namespace hal::linux_io {

namespace {

using ChipHandle = std::shared_ptr<gpiod_chip>;

class V1EventLine final : public GpioEventLine {
 public:
  V1EventLine(ChipHandle chip, gpiod_line* line) : chip_(std::move(chip)), line_(line) {}
  ~V1EventLine() override { gpiod_line_release(line_); }
  int wait(int64_t timeout_ns) override {
    struct timespec ts {};
    if (timeout_ns > 0) {
      ts.tv_sec = static_cast<time_t>(timeout_ns / 1'000'000'000);
      ts.tv_nsec = static_cast<long>(timeout_ns % 1'000'000'000);
    }
    return gpiod_line_event_wait(line_, &ts);
  }
  int read(GpioEdgeEvent* out, unsigned max) override {
    // One read() of the event fd for the whole batch (drains the queue).
    gpiod_line_event ev[16];
    const unsigned n_max = max < 16 ? max : 16;
    const int n = gpiod_line_event_read_multiple(line_, ev, n_max);
    if (n < 0) return -1;
    for (int i = 0; i < n; ++i) {
      out[i].ts_ns = static_cast<int64_t>(ev[i].ts.tv_sec) * 1'000'000'000 + ev[i].ts.tv_nsec;
      out[i].rising = ev[i].event_type == GPIOD_LINE_EVENT_RISING_EDGE;
    }
    return n;
  }

 private:
  ChipHandle chip_;  // released after the line (declared first, destroyed last)
  gpiod_line* line_;
};

class V1OutputLine final : public GpioOutputLine {
 public:
  V1OutputLine(ChipHandle chip, gpiod_line* line) : chip_(std::move(chip)), line_(line) {}
  ~V1OutputLine() override { gpiod_line_release(line_); }
  int set_value(int value) override { return gpiod_line_set_value(line_, value); }

 private:
  ChipHandle chip_;
  gpiod_line* line_;
};

class V1Chip final : public GpioChip {
 public:
  explicit V1Chip(ChipHandle chip) : chip_(std::move(chip)) {}
  std::unique_ptr<GpioEventLine> request_rising_edge(unsigned offset, const char* consumer) override {
    gpiod_line* line = gpiod_chip_get_line(chip_.get(), offset);
    if (line == nullptr) return nullptr;
    if (gpiod_line_request_rising_edge_events(line, consumer) < 0) return nullptr;
    return std::make_unique<V1EventLine>(chip_, line);
  }
  std::unique_ptr<GpioOutputLine> request_output(unsigned offset, const char* consumer, int initial) override {
    gpiod_line* line = gpiod_chip_get_line(chip_.get(), offset);
    if (line == nullptr) return nullptr;
    if (gpiod_line_request_output(line, consumer, initial) < 0) return nullptr;
    return std::make_unique<V1OutputLine>(chip_, line);
  }

 private:
  ChipHandle chip_;
};

class V1Provider final : public GpioProvider {
 public:
  std::shared_ptr<GpioChip> open_chip(const std::string& name) override {
    gpiod_chip* c = gpiod_chip_open_lookup(name.c_str());
    if (c == nullptr) {
      if (errno == 0) errno = ENODEV;
      return nullptr;
    }
    return std::make_shared<V1Chip>(ChipHandle(c, [](gpiod_chip* p) { gpiod_chip_close(p); }));
  }
};

}  // namespace

GpioProvider& gpiod_v1_provider() {
  static V1Provider provider;
  return provider;
}

}  // namespace hal::linux_io
