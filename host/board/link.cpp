#include "fw_host/link.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cinttypes>
#include <chrono>
#include <cstring>
#include <thread>

namespace fw_host {

std::unique_ptr<FileSerialPort> FileSerialPort::open(const std::string& path, std::string& err) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    err = "--rs485 " + path + ": cannot create: " + std::strerror(errno);
    return nullptr;
  }
  return std::unique_ptr<FileSerialPort>(new FileSerialPort(fd, path));
}

FileSerialPort::~FileSerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

hal::Status FileSerialPort::write(const uint8_t* data, size_t len, size_t& written) {
  written = 0;
  if (fd_ < 0 || write_errno_ != 0) return hal::Status::kIoError;
  while (written < len) {
    const ssize_t n = ::write(fd_, data + written, len - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      write_errno_ = errno;
      return hal::Status::kIoError;
    }
    written += static_cast<size_t>(n);
  }
  return hal::Status::kOk;
}

hal::Status FileSerialPort::read(uint8_t*, size_t, size_t& got, uint32_t) {
  got = 0;  // a file carries nothing back: no commands
  return hal::Status::kOk;
}

bool FileSerialPort::close(std::string& err) {
  if (fd_ < 0) return true;
  const int rc = ::close(fd_);
  const int close_errno = errno;
  fd_ = -1;
  if (write_errno_ != 0) {
    err = "--rs485 " + path_ + ": write failed: " + std::strerror(write_errno_);
    return false;
  }
  if (rc != 0) {
    err = "--rs485 " + path_ + ": close failed: " + std::strerror(close_errno);
    return false;
  }
  return true;
}

std::unique_ptr<HostLink> HostLink::open(const LinkOptions& opt, std::string& err) {
  std::unique_ptr<HostLink> h(new HostLink());
  struct stat st {};
  const bool exists = ::stat(opt.path.c_str(), &st) == 0;
  if (!exists && errno != ENOENT) {
    err = "--rs485 " + opt.path + ": " + std::strerror(errno);
    return nullptr;
  }
  if (!exists || S_ISREG(st.st_mode)) {
    h->file_ = FileSerialPort::open(opt.path, err);
    if (!h->file_) return nullptr;
    h->port_ = h->file_.get();
    h->description_ = "rs485: " + opt.path + ": file (the stream is written into it; no commands)";
  } else if (S_ISCHR(st.st_mode)) {
    hal::linux_io::SerialConfig cfg;
    cfg.path = opt.path;
    cfg.baud = opt.baud;
    cfg.direction = hal::linux_io::DirectionMode::kAuto;
    std::string why;
    h->tty_ = hal::linux_io::LinuxSerialPort::open(hal::linux_io::Sys::real(), cfg, nullptr, why);
    if (!h->tty_) {
      err = "--rs485 " + opt.path + ": " + why;
      return nullptr;
    }
    h->port_ = h->tty_.get();
    h->description_ = "rs485: " + h->tty_->description();
  } else {
    err = "--rs485 " + opt.path + ": not a regular file, serial device or pty";
    return nullptr;
  }
  h->via_.target = h->port_;
  h->link_ = std::make_unique<firmware::SurfaceLink>(&h->via_, opt.link);
  return h;
}

std::unique_ptr<HostLink> HostLink::replay_only(hal::trace::ReplayBus& bus, const firmware::LinkSettings& settings) {
  std::unique_ptr<HostLink> h(new HostLink());
  h->description_ = "rs485: none (the trace's link input is replayed; the stream is dropped)";
  h->link_ = std::make_unique<firmware::SurfaceLink>(&h->via_, settings);
  h->read_from(bus);
  return h;
}

void HostLink::record_reads(hal::trace::TraceRecorder& rec) {
  if (port_ == nullptr) return;
  recording_ = std::make_unique<hal::trace::RecordingSerialPort>(*port_, 0, rec);
  via_.target = recording_.get();
}

void HostLink::read_from(hal::trace::ReplayBus& bus) {
  bus.set_serial_output(0, port_);
  via_.target = &bus.serial_port(0);
  if (port_ != nullptr) description_ += " (commands from the trace)";
}

hal::Status HostLink::Via::write(const uint8_t* data, size_t len, size_t& written) {
  if (target != nullptr) return target->write(data, len, written);
  written = len;
  return hal::Status::kOk;
}

hal::Status HostLink::Via::read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) {
  got = 0;
  return target != nullptr ? target->read(data, cap, got, timeout_us) : hal::Status::kOk;
}

hal::Status HostLink::Via::set_direction(hal::SerialDirection dir) {
  return target != nullptr ? target->set_direction(dir) : hal::Status::kOk;
}

HostLink::~HostLink() = default;

LoopHooks HostLink::hooks() {
  LoopHooks k;
  k.tick = [this](const firmware::Tick& tick, firmware::ProbeLoop& loop) {
    last_t_ns_ = tick.t_ns;
    link_->on_tick(tick, firmware::link_inputs(loop));
    firmware::apply_link_settings(*link_, loop, applied_);
    if (reload_storage_ != nullptr && link_->calibration_loads() != calibration_loads_seen_) {
      calibration_loads_seen_ = link_->calibration_loads();
      loop.load_calibration(reload_storage_);
    }
  };
  k.boot_tick = [this](int64_t t_ns) {
    last_t_ns_ = t_ns;
    link_->service(t_ns);
  };
  k.event = [this](const firmware::LoopEvent& e, const firmware::ProbeLoop&, int64_t t_ns, const char* text) {
    link_->on_loop_event(e, t_ns, text);
  };
  return k;
}

bool HostLink::finish(uint32_t timeout_ms, std::string& err) {
  // A pty peer (socat, probe-surface) may still be reading: give it the
  // queue's tail, polling, for at most timeout_ms.
  using clock = std::chrono::steady_clock;
  const auto deadline = clock::now() + std::chrono::milliseconds(timeout_ms);
  via_.target = port_;
  recording_.reset();
  link_->service(last_t_ns_);
  while (!link_->tx_queue().empty() && clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    link_->service(last_t_ns_);
  }
  if (file_) return file_->close(err);
  return true;
}

std::string HostLink::summary() const {
  const firmware::LinkCounters& c = link_->counters();
  const comms::TxCounters& tx = link_->tx_counters();
  const comms::RxCounters& rx = link_->rx_counters();
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "link: queued %u frames (telemetry %u, status %u, event %u, survey %u, reply %u), "
                "tx dropped %u frames (%u B), sent %u B, left %zu B; rx %" PRIu64 " B, frames ok %u, bad %u "
                "(cobs %u, crc %u, length %u, version %u, overflow %u), seq gaps %u; commands acked %u, "
                "nacked %u",
                tx.frames_queued, c.telemetry_queued, c.status_queued, c.events_queued, c.surveys_queued,
                c.replies_queued, tx.frames_dropped, tx.bytes_dropped, tx.bytes_sent, link_->tx_queue().size(),
                rx.bytes, rx.frames_ok, rx.bad_frames(), rx.cobs_errors, rx.crc_errors, rx.length_errors,
                rx.version_errors, rx.overflow_errors, rx.seq_gaps, c.commands_acked, c.commands_nacked);
  return buf;
}

}  // namespace fw_host
