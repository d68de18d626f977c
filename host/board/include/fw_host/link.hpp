#pragma once
// The surface link on the host: opens what `probe-fw --rs485 PATH` names (a
// tty/pty through hal/linux's serial port, or a plain file the stream is
// written into), runs a firmware::SurfaceLink on it from the run loop's hooks,
// and reports what it did. Host only.
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "firmware/surface_link.hpp"
#include "fw_host/run.hpp"
#include "hal/linux/serial.hpp"
#include "hal/serial.hpp"
#include "hal/trace/recorder.hpp"
#include "hal/trace/replay.hpp"

namespace fw_host {

/// A write-only "line" into a regular file: every byte is taken at once, so
/// the file holds the whole stream (no drops). Reads find nothing.
class FileSerialPort final : public hal::SerialPort {
 public:
  /// Creates or truncates `path`. nullptr with one line in `err` on failure.
  static std::unique_ptr<FileSerialPort> open(const std::string& path, std::string& err);
  ~FileSerialPort();
  FileSerialPort(const FileSerialPort&) = delete;
  FileSerialPort& operator=(const FileSerialPort&) = delete;

  hal::Status write(const uint8_t* data, size_t len, size_t& written) override;
  hal::Status read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) override;
  hal::Status set_direction(hal::SerialDirection) override { return hal::Status::kOk; }
  /// False with `err` when a write failed or the close did.
  bool close(std::string& err);

 private:
  explicit FileSerialPort(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  int fd_ = -1;
  std::string path_;
  int write_errno_ = 0;
};

struct LinkOptions {
  std::string path;        ///< --rs485
  uint32_t baud = 115200;  ///< --baud (ttys only)
  firmware::LinkSettings link{};
};

/// The link, its port, and the hooks that drive it from run_loop.
class HostLink {
 public:
  /// Opens the port. nullptr with one line in `err` (naming the path) on failure.
  static std::unique_ptr<HostLink> open(const LinkOptions& opt, std::string& err);
  /// A replay's link when no --rs485 was given but the trace holds the
  /// link's input: the commands are applied, the stream is dropped.
  static std::unique_ptr<HostLink> replay_only(hal::trace::ReplayBus& bus, const firmware::LinkSettings& settings);
  ~HostLink();

  /// Before the run: every read of the port goes into `rec` as well
  /// (hal::trace::RecordingSerialPort, port 0), so a replay of the trace
  /// receives the same commands on the same ticks.
  void record_reads(hal::trace::TraceRecorder& rec);
  /// Before the run: the link reads from the trace's serial-read records
  /// (port 0) instead of the port, which receives the replayed stream only.
  void read_from(hal::trace::ReplayBus& bus);

  /// After each calibration-commit the link takes, the loop reloads its
  /// calibration from `storage` (a replay: the recorded read of the live
  /// run's reload; null: no reload). The link's LinkSettings name the store.
  void reload_calibration_from(hal::NvStorage* storage) { reload_storage_ = storage; }

  /// Hooks for RunOptions/run_sim: every reported tick and loop event go to
  /// the link.
  LoopHooks hooks();
  /// After the run: the link goes back to its own port (a recording's
  /// recorder is closed and gone, a replay's records are used up), then the
  /// line gets up to `timeout_ms` to take what is still queued (a pty peer
  /// that reads slowly), then it is closed. False with `err` when the file
  /// could not be written.
  bool finish(uint32_t timeout_ms, std::string& err);

  /// "rs485: PATH: file (the stream is written into it)" or the serial
  /// port's description (rate, framing, direction and why).
  const std::string& description() const { return description_; }
  /// The end-of-run summary line (README "probe-fw"): frames queued by kind,
  /// drops, command-link counters.
  std::string summary() const;
  const firmware::SurfaceLink& link() const { return *link_; }

 private:
  HostLink() = default;
  /// The port the SurfaceLink is built on, forwarding to `target`: the port
  /// itself, its recording decorator or a replay's serial port. Switching it
  /// keeps the link's state (queue, counters, settings); a null target
  /// reads nothing and takes every write.
  class Via final : public hal::SerialPort {
   public:
    hal::Status write(const uint8_t* data, size_t len, size_t& written) override;
    hal::Status read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) override;
    hal::Status set_direction(hal::SerialDirection dir) override;
    hal::SerialPort* target = nullptr;
  };
  Via via_;
  std::unique_ptr<hal::linux_io::LinuxSerialPort> tty_;  // a tty/pty, or null
  std::unique_ptr<FileSerialPort> file_;
  hal::SerialPort* port_ = nullptr;
  std::unique_ptr<hal::trace::RecordingSerialPort> recording_;
  std::unique_ptr<firmware::SurfaceLink> link_;
  std::string description_;
  int64_t last_t_ns_ = 0;
  firmware::AppliedLinkSettings applied_;  // what the surface set, handed to the loop
  hal::NvStorage* reload_storage_ = nullptr;
  uint32_t calibration_loads_seen_ = 0;
};

}  // namespace fw_host
