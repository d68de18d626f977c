#include "fw_host/tool_links.hpp"

#include <CLI/CLI.hpp>

namespace fw_host {

void add_tool_link_options(CLI::App& app, ToolLinkArgs& args) {
  app.add_option("--modbus-address", args.modbus_address,
                 "Modbus RTU slave address for --rs485-mode modbus (1..247, default 1)");
  app.add_option("--can", args.can,
                 "CAN tool bus: sim (simulated bus, UDP multicast on 127.0.0.1), sim:GROUP:PORT, "
                 "or a SocketCAN interface (can0)");
}

std::unique_ptr<ToolLinks> ToolLinks::open(const ToolLinkArgs& args, bool modbus, const std::string& rs485_path,
                                           uint32_t baud, std::string& err) {
  // Checked even without modbus mode: a bad value on the line is an error.
  if (args.modbus_address < 1 || args.modbus_address > 247) {
    err = "--modbus-address " + std::to_string(args.modbus_address) + ": must be 1..247 (Modbus serial line §2.2)";
    return nullptr;
  }
  std::unique_ptr<ToolLinks> links(new ToolLinks());
  if (modbus) {
    if (rs485_path.empty()) {
      err = "--rs485-mode modbus needs --rs485 PATH (a tty or pty)";
      return nullptr;
    }
    ModbusLinkOptions mo;
    mo.path = rs485_path;
    mo.baud = baud;
    mo.address = static_cast<uint8_t>(args.modbus_address);
    links->modbus_ = ModbusLink::open(mo, err);
    if (!links->modbus_) {
      err = "--rs485 " + rs485_path + " (modbus): " + err;
      return nullptr;
    }
  }
  if (!args.can.empty()) {
    CanLinkOptions co;
    co.bus = args.can;
    links->can_ = CanLink::open(co, err);
    if (!links->can_) {
      err = "--can " + args.can + ": " + err;
      return nullptr;
    }
  }
  return links;
}

void ToolLinks::on_tick(const firmware::Tick& tick, firmware::ProbeLoop& loop) {
  LoopHealth h;
  h.overruns = loop.timing().overruns;
  h.missed_edges = loop.timing().missed_edges;
  for (int u = 0; u < firmware::kUnits; ++u) h.imu_crc_errors[u] = loop.unit(u).counters().crc_errors;
  const uint32_t index = ticks_++;
  if (modbus_) {
    modbus_->on_tick(tick, h);
    modbus_->pace_and_service(tick.t_ns);
    // A master wrote D (mm) or the declination (0.01 deg, i16): hand the
    // changed one to the loop (the others keep the loop's configuration).
    const float d_m = static_cast<float>(modbus_->registers().holding(modbus::holding::kDMm)) * 0.001f;
    const float dec_deg =
        static_cast<float>(static_cast<int16_t>(modbus_->registers().holding(modbus::holding::kDeclination))) * 0.01f;
    const firmware::HandOver handed = firmware::hand_over_runtime(loop, mb_applied_, d_m, dec_deg);
    if (handed != firmware::HandOver::kUnchanged) {
      const fusion::OrientationCore::Settings& now = loop.orientation_settings();
      std::fprintf(stderr, "probe-fw: modbus: D %.3f m, declination %.2f deg %s\n", static_cast<double>(now.geometry.d_m()),
                   static_cast<double>(now.declination_deg),
                   handed == firmware::HandOver::kApplied ? "in use from the next tick" : "refused by the loop");
    }
  }
  if (can_) can_->on_tick(to_probe_values(tick, index, h));
}

LoopHooks ToolLinks::chain(LoopHooks base) {
  if (empty()) return base;
  LoopHooks hooks = base;
  auto base_tick = base.tick;
  hooks.tick = [this, base_tick](const firmware::Tick& tick, firmware::ProbeLoop& loop) {
    if (base_tick) base_tick(tick, loop);
    on_tick(tick, loop);
  };
  return hooks;
}

void ToolLinks::describe(std::FILE* f) const {
  if (modbus_) std::fprintf(f, "probe-fw: %s\n", modbus_->describe().c_str());
  if (can_) std::fprintf(f, "probe-fw: %s\n", can_->describe().c_str());
}

void ToolLinks::summary(std::FILE* f) const {
  if (modbus_) std::fprintf(f, "%s\n", modbus_->summary().c_str());
  if (can_) std::fprintf(f, "%s\n", can_->summary().c_str());
}

}  // namespace fw_host
