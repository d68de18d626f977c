#pragma once
// probe-fw's end of the CAN tool bus (`--can IF`): every `decimation` ticks
// (default 8: 25.6 Hz, as the RS485 telemetry) while streaming it sends the
// telemetry subset (0x180+N) and status (0x280+N) frames of comms/can, and
// it answers each command on 0x600+N with a reply on 0x580+N. The bus is
// hal/sim's multicast bus for "sim" / "sim:GROUP:PORT", or SocketCAN
// (hal/linux) for an interface name. Never waits: commands are polled with
// a zero timeout, a bounded number per tick.
#include <cstdint>
#include <memory>
#include <string>

#include "comms/can/tool_bus.hpp"
#include "comms/modbus/probe_registers.hpp"
#include "hal/can.hpp"

namespace hal::sim {
class CanMulticastBus;
}
namespace hal::linux_io {
class LinuxCanBus;
}

namespace fw_host {

struct CanLinkOptions {
  std::string bus = "sim";    ///< "sim", "sim:GROUP:PORT" or an interface ("can0")
  uint8_t node = canbus::kDefaultNode;
  uint16_t decimation = 8;
  uint32_t max_commands_per_tick = 8;  ///< bounds the work a flood can cause
};

struct CanLinkCounters {
  uint32_t telemetry_sent = 0;
  uint32_t status_sent = 0;
  uint32_t commands_acked = 0;
  uint32_t commands_nacked = 0;
  uint32_t send_errors = 0;
  uint32_t other_frames = 0;  ///< frames on the bus that are not our commands
};

class CanLink {
 public:
  static std::unique_ptr<CanLink> open(const CanLinkOptions& opt, std::string& err);
  ~CanLink();

  /// One tick's values (fw_host::to_probe_values, the same mapping as the
  /// Modbus registers): serve commands, then send telemetry when due.
  void on_tick(const modbus::ProbeValues& v);

  bool streaming() const { return streaming_; }
  uint16_t decimation() const { return decimation_; }
  float md_m() const { return md_m_; }
  const CanLinkCounters& counters() const { return counters_; }
  std::string describe() const;
  std::string summary() const;

 private:
  CanLink() = default;
  void serve_commands(const modbus::ProbeValues& v);
  void send_telemetry(const modbus::ProbeValues& v);
  void send_status(const modbus::ProbeValues& v);
  bool send(const hal::CanFrame& f);

  std::unique_ptr<hal::sim::CanMulticastBus> sim_;
  std::unique_ptr<hal::linux_io::LinuxCanBus> socketcan_;
  hal::CanBus* bus_ = nullptr;
  std::string description_;
  CanLinkOptions opt_;
  bool streaming_ = true;
  uint16_t decimation_ = 8;
  uint32_t since_send_ = 0;
  uint8_t sequence_ = 0;
  float md_m_ = 0.0f;
  CanLinkCounters counters_{};
};

}  // namespace fw_host
