#pragma once
// A fake libgpiod at the GpioProvider/GpioChip/line seam (gpio-mockup and
// gpio-sim are absent here: linux-hal.md §2). Events are scheduled on the fake
// clock; the line's queue holds 16 events and drops the NEWEST when full, as
// the v1 kernel ABI does (§2).
#include <cerrno>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "fake_sys.hpp"
#include "hal/linux/gpio_chip.hpp"

namespace fake {

struct EventLineState {
  std::deque<hal::linux_io::GpioEdgeEvent> queued;             ///< in the kernel queue
  std::deque<std::pair<int64_t, hal::linux_io::GpioEdgeEvent>> future;  ///< (arrival ns, event)
  uint32_t dropped = 0;
  int fail_wait_errno = 0;   ///< next wait() fails with this (once)
  int64_t wake_latency_ns = 0;  ///< clock advance between an edge and our wake-up
  std::vector<int64_t> wait_timeouts;  ///< every wait() timeout, in order
};

class EventLine final : public hal::linux_io::GpioEventLine {
 public:
  EventLine(Clock& clock, std::shared_ptr<EventLineState> s) : clock_(clock), s_(std::move(s)) {}
  int wait(int64_t timeout_ns) override {
    s_->wait_timeouts.push_back(timeout_ns);
    if (s_->fail_wait_errno != 0) {
      errno = s_->fail_wait_errno;
      s_->fail_wait_errno = 0;
      return -1;
    }
    arrive(clock_.t_ns);
    if (!s_->queued.empty()) return 1;
    if (!s_->future.empty() && s_->future.front().first <= clock_.t_ns + timeout_ns) {
      clock_.t_ns = s_->future.front().first + s_->wake_latency_ns;
      arrive(clock_.t_ns);
      return 1;
    }
    clock_.t_ns += timeout_ns;
    arrive(clock_.t_ns);
    return 0;
  }
  int read(hal::linux_io::GpioEdgeEvent* out, unsigned max) override {
    int n = 0;
    while (n < static_cast<int>(max) && !s_->queued.empty()) {
      out[n++] = s_->queued.front();
      s_->queued.pop_front();
    }
    return n;
  }

 private:
  void arrive(int64_t now) {
    while (!s_->future.empty() && s_->future.front().first <= now) {
      if (s_->queued.size() < 16) {
        s_->queued.push_back(s_->future.front().second);
      } else {
        ++s_->dropped;  // v1: newest dropped on overflow
      }
      s_->future.pop_front();
    }
  }
  Clock& clock_;
  std::shared_ptr<EventLineState> s_;
};

struct OutputLineState {
  std::vector<int> values;  ///< every electrical level driven, the request's initial first
  int fail_errno = 0;
};

class OutputLine final : public hal::linux_io::GpioOutputLine {
 public:
  explicit OutputLine(std::shared_ptr<OutputLineState> s) : s_(std::move(s)) {}
  int set_value(int v) override {
    if (s_->fail_errno != 0) {
      errno = s_->fail_errno;
      return -1;
    }
    s_->values.push_back(v);
    return 0;
  }

 private:
  std::shared_ptr<OutputLineState> s_;
};

class Chip final : public hal::linux_io::GpioChip {
 public:
  Chip(Clock& clock, std::map<unsigned, std::shared_ptr<EventLineState>>& ev,
       std::map<unsigned, std::shared_ptr<OutputLineState>>& out, std::map<unsigned, int>& busy)
      : clock_(clock), ev_(ev), out_(out), busy_(busy) {}
  std::unique_ptr<hal::linux_io::GpioEventLine> request_rising_edge(unsigned offset, const char*) override {
    if (busy_.count(offset) != 0) {
      errno = busy_[offset];
      return nullptr;
    }
    auto& s = ev_[offset];
    if (!s) s = std::make_shared<EventLineState>();
    return std::make_unique<EventLine>(clock_, s);
  }
  std::unique_ptr<hal::linux_io::GpioOutputLine> request_output(unsigned offset, const char*, int initial) override {
    if (busy_.count(offset) != 0) {
      errno = busy_[offset];
      return nullptr;
    }
    auto& s = out_[offset];
    if (!s) s = std::make_shared<OutputLineState>();
    s->values.push_back(initial);
    return std::make_unique<OutputLine>(s);
  }

 private:
  Clock& clock_;
  std::map<unsigned, std::shared_ptr<EventLineState>>& ev_;
  std::map<unsigned, std::shared_ptr<OutputLineState>>& out_;
  std::map<unsigned, int>& busy_;
};

class Gpio final : public hal::linux_io::GpioProvider {
 public:
  explicit Gpio(Clock& clock) : clock_(clock) {}
  std::shared_ptr<hal::linux_io::GpioChip> open_chip(const std::string& name) override {
    opened.push_back(name);
    if (missing.count(name) != 0) {
      errno = ENOENT;
      return nullptr;
    }
    return std::make_shared<Chip>(clock_, events, outputs, busy);
  }
  std::map<unsigned, std::shared_ptr<EventLineState>> events;
  std::map<unsigned, std::shared_ptr<OutputLineState>> outputs;
  std::map<unsigned, int> busy;  ///< offset → errno on request
  std::map<std::string, int> missing;
  std::vector<std::string> opened;

 private:
  Clock& clock_;
};

}  // namespace fake
