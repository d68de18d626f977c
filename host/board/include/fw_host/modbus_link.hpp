#pragma once
// probe-fw's Modbus RTU slave on the RS485 port (`--rs485 PATH --rs485-mode
// modbus`): comms/modbus's framer, slave and register map on a hal/linux
// serial port (a tty or a pty), serviced from the loop's tick callback.
//
// Host timing: userspace cannot stamp each byte as it arrives (linux-hal.md
// §5), so every byte of one read() carries the time that read returned. A
// request written in one piece therefore never shows an inner gap, and its
// end is seen t3.5 after the last read that carried bytes of it: the port is
// read with a timeout of the time left to t3.5 while a frame is open, so a
// response leaves ≈ t3.5 + scheduling latency after the request, not a tick
// later.
#include <cstdint>
#include <memory>
#include <string>

#include "comms/modbus/probe_registers.hpp"
#include "comms/modbus/slave.hpp"
#include "firmware/probe_loop.hpp"
#include "hal/linux/serial.hpp"

namespace fw_host {

/// Loop health the tick does not carry (zero when the caller has none).
struct LoopHealth {
  uint32_t overruns = 0;
  uint32_t missed_edges = 0;
  uint32_t imu_crc_errors[firmware::kUnits] = {0, 0};
};

/// THE one place that chooses what the Modbus registers (and the CAN
/// telemetry, which is built from these values) show. Azimuth and
/// inclination are firmware::reported_attitude(): the SL-KF, or IMU A's
/// baseline KF before the SL-KF has started (rig θz/θy). Toolfaces, fields and
/// rates come from the primary unit (IMU A when both run). `tick_index`
/// counts the ticks reported so far, starting at 0.
modbus::ProbeValues to_probe_values(const firmware::Tick& tick, uint32_t tick_index, const LoopHealth& health);

struct ModbusLinkOptions {
  std::string path;           ///< tty or pty
  uint32_t baud = 115200;     ///< 8N1 (the RS485 line's framing)
  uint8_t address = 1;        ///< 1..247
};

struct ModbusLinkCounters {
  uint32_t responses_written = 0;
  uint32_t bytes_dropped = 0;   ///< a response the port would not take (line stuck)
  uint32_t read_errors = 0;
  uint32_t late_ticks = 0;      ///< pacing: a tick's wall time had already passed
};

class ModbusLink {
 public:
  /// Opens the port (raw 8N1, hal/linux) and sets the slave address.
  /// nullptr with one line in `err` (bad address, unsupported baud, a path
  /// that is not a tty).
  static std::unique_ptr<ModbusLink> open(const ModbusLinkOptions& opt, std::string& err);

  /// Refresh the input registers from this tick (every `decimation`-th
  /// call, holding register 6), then serve requests without waiting.
  void on_tick(const firmware::Tick& tick, const LoopHealth& health = {});
  /// Serve requests until the monotonic clock reaches `deadline_ns`
  /// (≤ now: one pass that does not wait).
  void service_until(int64_t deadline_ns);
  /// Pace the simulated loop at wall-clock speed: the first call anchors
  /// the tick's time to now; each call then serves requests until the wall
  /// time of `tick_t_ns`. This is --realtime for a loop that has no pacing
  /// of its own.
  void pace_and_service(int64_t tick_t_ns);

  const modbus::Slave& slave() const { return slave_; }
  const modbus::ProbeRegisters& registers() const { return regs_; }
  const ModbusLinkCounters& counters() const { return counters_; }
  /// Start-up log line: port, rate, address, timers, direction control.
  std::string describe() const;
  /// End-of-run lines: frames, CRC errors, bad frames, exceptions, writes.
  std::string summary() const;

 private:
  ModbusLink(std::unique_ptr<hal::linux_io::LinuxSerialPort> port, const ModbusLinkOptions& opt);
  void send(const modbus::Response& r);
  void after_request();
  static int64_t now_ns();

  std::unique_ptr<hal::linux_io::LinuxSerialPort> port_;
  ModbusLinkOptions opt_;
  modbus::ProbeRegisters regs_;
  modbus::Slave slave_;
  modbus::ProbeValues last_{};
  uint32_t ticks_ = 0;
  uint32_t since_refresh_ = 0;
  bool have_values_ = false;
  bool anchored_ = false;
  int64_t wall0_ns_ = 0, tick0_ns_ = 0;
  ModbusLinkCounters counters_{};
};

}  // namespace fw_host
