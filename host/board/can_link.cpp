#include "fw_host/can_link.hpp"

#include <cstdio>

#include "hal/linux/can.hpp"
#include "hal/linux/sys.hpp"
#include "hal/sim/can_multicast.hpp"

namespace fw_host {

std::unique_ptr<CanLink> CanLink::open(const CanLinkOptions& opt, std::string& err) {
  if (opt.node < 1 || opt.node > canbus::kMaxNode) {
    err = "CAN node id " + std::to_string(opt.node) + ": must be 1..127";
    return nullptr;
  }
  if (opt.decimation < 1 || opt.decimation > canbus::kMaxDecimation) {
    err = "CAN decimation " + std::to_string(opt.decimation) + ": must be 1..1024";
    return nullptr;
  }
  std::unique_ptr<CanLink> link(new CanLink());
  link->opt_ = opt;
  link->decimation_ = opt.decimation;
  if (hal::sim::is_can_sim_spec(opt.bus)) {
    hal::sim::CanMulticastAddress addr;
    if (!hal::sim::parse_can_sim_spec(opt.bus, addr, err)) return nullptr;
    link->sim_ = hal::sim::CanMulticastBus::open(addr, err);
    if (!link->sim_) return nullptr;
    link->bus_ = link->sim_.get();
    link->description_ = link->sim_->description() + " (simulated bus: UDP multicast on 127.0.0.1)";
  } else {
    hal::linux_io::CanConfig cfg;
    cfg.interface = opt.bus;
    link->socketcan_ = hal::linux_io::LinuxCanBus::open(hal::linux_io::Sys::real(), cfg, err);
    if (!link->socketcan_) return nullptr;
    link->bus_ = link->socketcan_.get();
    link->description_ = link->socketcan_->description() + " (SocketCAN)";
  }
  return link;
}

CanLink::~CanLink() = default;

std::string CanLink::describe() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "can: node %u on %s, telemetry 0x%03X + status 0x%03X every %u ticks, commands 0x%03X",
                static_cast<unsigned>(opt_.node), description_.c_str(),
                static_cast<unsigned>(canbus::telemetry_id(opt_.node)),
                static_cast<unsigned>(canbus::status_id(opt_.node)), static_cast<unsigned>(decimation_),
                static_cast<unsigned>(canbus::command_id(opt_.node)));
  return buf;
}

std::string CanLink::summary() const {
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "can: telemetry %u, status %u, commands acked %u, nacked %u, send errors %u, other frames %u",
                counters_.telemetry_sent, counters_.status_sent, counters_.commands_acked,
                counters_.commands_nacked, counters_.send_errors, counters_.other_frames);
  return buf;
}

bool CanLink::send(const hal::CanFrame& f) {
  if (bus_->send(f) == hal::Status::kOk) return true;
  ++counters_.send_errors;
  return false;
}

void CanLink::send_telemetry(const modbus::ProbeValues& v) {
  // The same encodings as the Modbus input registers (0.01 deg, 0xFFFF = not valid).
  bool nf = false;
  canbus::Telemetry t;
  t.azimuth_cdeg = modbus::encode_angle_cdeg(v.azimuth_deg, v.azimuth_valid, nf);
  const float inc = v.inclination_deg < 0.0f ? 0.0f : (v.inclination_deg > 180.0f ? 180.0f : v.inclination_deg);
  t.inclination_cdeg = modbus::encode_unsigned(inc, 100.0f, v.inclination_valid, nf);
  t.gravity_toolface_cdeg = modbus::encode_angle_cdeg(v.gravity_toolface_deg, v.gravity_toolface_valid, nf);
  t.magnetic_toolface_cdeg = modbus::encode_angle_cdeg(v.magnetic_toolface_deg, v.magnetic_toolface_valid, nf);
  if (send(canbus::encode(t, opt_.node))) ++counters_.telemetry_sent;
  send_status(v);
}

void CanLink::send_status(const modbus::ProbeValues& v) {
  // Status bits as the Modbus status register shows them (valid bits from
  // what is encoded): one refresh of a scratch register map.
  modbus::ProbeRegisters regs;
  regs.refresh(v, modbus::RxCounters{}, modbus::SlaveCounters{});
  canbus::Status s;
  s.status = regs.input(modbus::input::kStatus);
  s.tick = v.tick;
  s.sequence = sequence_++;
  s.nacks = static_cast<uint8_t>(counters_.commands_nacked & 0xFFu);
  if (send(canbus::encode(s, opt_.node))) ++counters_.status_sent;
}

void CanLink::serve_commands(const modbus::ProbeValues& v) {
  for (uint32_t i = 0; i < opt_.max_commands_per_tick; ++i) {
    hal::CanFrame f;
    if (bus_->receive(f, 0) != hal::Status::kOk) return;
    const canbus::CommandParse p = canbus::parse_command(f, opt_.node);
    if (!p.for_us) {
      ++counters_.other_frames;
      continue;
    }
    if (p.result != canbus::Result::kOk) {
      ++counters_.commands_nacked;
      send(canbus::encode(p.nack, opt_.node));
      continue;
    }
    canbus::Reply r;
    r.code = static_cast<uint8_t>(p.command.code);
    r.sequence = p.command.sequence;
    r.result = canbus::Result::kOk;
    switch (p.command.code) {
      case canbus::CommandCode::kPing: r.value = canbus::kProtocolVersion; break;
      case canbus::CommandCode::kSetDecimation:
        decimation_ = p.command.decimation;
        since_send_ = 0;
        r.value = decimation_;
        break;
      case canbus::CommandCode::kStartStreaming: streaming_ = true; r.value = 1.0f; break;
      case canbus::CommandCode::kStopStreaming: streaming_ = false; r.value = 0.0f; break;
      case canbus::CommandCode::kSetMeasuredDepth: md_m_ = p.command.md_m; r.value = md_m_; break;
      case canbus::CommandCode::kResetCounters:
        counters_ = CanLinkCounters{};
        r.value = 0.0f;
        break;
      case canbus::CommandCode::kRequestStatus: send_status(v); r.value = 1.0f; break;
    }
    ++counters_.commands_acked;
    send(canbus::encode(r, opt_.node));
  }
}

void CanLink::on_tick(const modbus::ProbeValues& v) {
  serve_commands(v);
  if (!streaming_) return;
  if (since_send_ == 0) send_telemetry(v);
  if (++since_send_ >= decimation_) since_send_ = 0;
}

}  // namespace fw_host
