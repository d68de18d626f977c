#pragma once
// probe-fw's Modbus and CAN links as one unit for main.cpp: their command
// line options (--modbus-address, --can), opening them, chaining them into
// the run loop's hooks, and their end-of-run summary. The RS485 options
// (--rs485, --baud, --rs485-mode) belong to the stream link (fw_host/link.hpp);
// with --rs485-mode modbus the port named by --rs485 is this file's.
#include <cstdio>
#include <memory>
#include <string>

#include "firmware/surface_link.hpp"
#include "fw_host/can_link.hpp"
#include "fw_host/modbus_link.hpp"
#include "fw_host/run.hpp"

namespace CLI {
class App;
}

namespace fw_host {

struct ToolLinkArgs {
  int modbus_address = 1;  ///< --modbus-address (1..247)
  std::string can;         ///< --can: "sim", "sim:GROUP:PORT" or an interface; empty: no CAN
};

/// Adds --modbus-address and --can to probe-fw's command line.
void add_tool_link_options(CLI::App& app, ToolLinkArgs& args);

class ToolLinks {
 public:
  /// Opens the Modbus slave on `rs485_path` when `modbus` (the path must be
  /// a tty or pty) and the CAN link when args.can is set. nullptr with one
  /// line in `err` when something cannot be opened or a value is out of
  /// range; an empty ToolLinks when neither is asked for.
  static std::unique_ptr<ToolLinks> open(const ToolLinkArgs& args, bool modbus, const std::string& rs485_path,
                                         uint32_t baud, std::string& err);

  bool empty() const { return !modbus_ && !can_; }
  /// Hooks that run `base` first, then these links. The Modbus slave paces
  /// the loop to the wall clock itself (serving requests while it waits):
  /// a master can only poll a probe that runs at its real rate.
  LoopHooks chain(LoopHooks base);
  /// Start-up lines (one per link) and the end-of-run summary lines.
  void describe(std::FILE* f) const;
  void summary(std::FILE* f) const;

  ModbusLink* modbus() { return modbus_.get(); }
  CanLink* can() { return can_.get(); }

 private:
  /// Also hands a Modbus write of D or the declination to the loop.
  void on_tick(const firmware::Tick& tick, firmware::ProbeLoop& loop);

  std::unique_ptr<ModbusLink> modbus_;
  std::unique_ptr<CanLink> can_;
  uint32_t ticks_ = 0;
  // The Modbus D / declination holding registers as last handed to the loop.
  firmware::AppliedLinkSettings mb_applied_;
};

}  // namespace fw_host
