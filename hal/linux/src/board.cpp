#include "hal/linux/board.hpp"

#include <cerrno>

namespace hal::linux_io {

namespace {
constexpr const char* kUnitName[kBoardUnits] = {"a", "b"};
}

std::unique_ptr<LinuxBoard> LinuxBoard::open(const BoardConfig& cfg, std::string& err) {
  return open(cfg, Sys::real(), gpiod_v1_provider(), err);
}

std::shared_ptr<GpioChip> LinuxBoard::chip(GpioProvider& gpio, const std::string& name, const std::string& key,
                                           std::string& err) {
  auto it = chips_.find(name);
  if (it != chips_.end()) return it->second;
  std::shared_ptr<GpioChip> c = gpio.open_chip(name);
  if (!c) {
    err = key + ": " + name + ": " + errno_text(errno);
    return nullptr;
  }
  chips_[name] = c;
  return c;
}

std::unique_ptr<LinuxBoard> LinuxBoard::open(const BoardConfig& cfg, Sys& sys, GpioProvider& gpio,
                                             std::string& err, hal::Clock* clock) {
  // One line and a null board for every failure, even an allocation failure.
  try {
    return open_impl(cfg, sys, gpio, err, clock);
  } catch (const std::exception& e) {
    err = std::string("board: ") + e.what();
  } catch (...) {
    err = "board: unknown error";
  }
  return nullptr;
}

std::unique_ptr<LinuxBoard> LinuxBoard::open_impl(const BoardConfig& cfg, Sys& sys, GpioProvider& gpio,
                                                  std::string& err, hal::Clock* clock) {
  std::unique_ptr<LinuxBoard> b(new LinuxBoard(cfg, clock));
  std::string e;
  for (int u = 0; u < kBoardUnits; ++u) {
    const UnitConfig& unit = cfg.unit[u];
    if (!unit.fitted) continue;
    SpiConfig sc;
    sc.path = unit.spi;
    sc.chip_select = static_cast<uint8_t>(u);
    sc.max_speed_hz = cfg.spi_max_speed_hz;
    b->spi_[u] = LinuxSpiDevice::open(sys, b->clock(), sc, e);
    if (!b->spi_[u]) {
      err = std::string("spi.") + kUnitName[u] + ": " + e;
      return nullptr;
    }
  }
  for (int u = 0; u < kBoardUnits; ++u) {
    const UnitConfig& unit = cfg.unit[u];
    if (!unit.fitted) continue;
    const std::string dkey = std::string("gpio.data_ready.") + kUnitName[u];
    auto dchip = b->chip(gpio, unit.data_ready.chip, dkey, err);
    if (!dchip) return nullptr;
    b->drdy_[u] = open_data_ready(*dchip, unit.data_ready.chip, unit.data_ready.offset, b->clock(), e);
    if (!b->drdy_[u]) {
      err = dkey + ": " + e;
      return nullptr;
    }
    if (unit.reset.present) {
      const std::string rkey = std::string("gpio.reset.") + kUnitName[u];
      auto rchip = b->chip(gpio, unit.reset.chip, rkey, err);
      if (!rchip) return nullptr;
      // ADIS16448 RST is active low (adis16448.md §4).
      b->reset_[u] = open_output_line(*rchip, unit.reset.chip, unit.reset.offset, "probe-imu-reset", true, e);
      if (!b->reset_[u]) {
        err = rkey + ": " + e;
        return nullptr;
      }
    }
  }
  std::unique_ptr<GpioOutputLine> de;
  if (cfg.serial.direction == DirectionMode::kGpio) {
    auto dchip = b->chip(gpio, cfg.serial_de.chip, "serial.de_line", err);
    if (!dchip) return nullptr;
    // Requested in the receive state; the port drives it from then on.
    de = dchip->request_output(cfg.serial_de.offset, "probe-rs485-de", cfg.serial.de_active_low ? 1 : 0);
    if (!de) {
      err = "serial.de_line: " + cfg.serial_de.chip + " line " + std::to_string(cfg.serial_de.offset) + ": " +
            errno_text(errno);
      return nullptr;
    }
  }
  b->serial_ = LinuxSerialPort::open(sys, cfg.serial, std::move(de), e);
  if (!b->serial_) {
    err = "serial.device: " + e;
    return nullptr;
  }
  if (cfg.can_enabled) {
    b->can_ = LinuxCanBus::open(sys, cfg.can, e);
    if (!b->can_) {
      err = "can.interface: " + e;
      return nullptr;
    }
  }
  return b;
}

UnitPorts LinuxBoard::ports(int unit) {
  UnitPorts p;
  p.spi = spi_[unit].get();
  p.data_ready = drdy_[unit].get();
  p.reset = reset_[unit].get();
  return p;
}

std::vector<std::string> LinuxBoard::describe() const {
  std::vector<std::string> lines;
  for (int u = 0; u < kBoardUnits; ++u) {
    const UnitConfig& unit = cfg_.unit[u];
    std::string l = std::string("imu ") + static_cast<char>('A' + u) + ": ";
    if (!unit.fitted) {
      lines.push_back(l + "not fitted (single-IMU)");
      continue;
    }
    l += unit.spi + " mode 3, max " + std::to_string(cfg_.spi_max_speed_hz) + " Hz, bufsiz " +
         std::to_string(spi_[u]->bufsiz()) + "; data-ready " + drdy_[u]->name() + "; reset " +
         (reset_[u] ? unit.reset.chip + " line " + std::to_string(unit.reset.offset) + " (active low)"
                    : std::string("none (software reset)"));
    lines.push_back(l);
  }
  lines.push_back("serial: " + serial_->description());
  lines.push_back("can: " + (can_ ? can_->description() : std::string("not configured")));
  return lines;
}

}  // namespace hal::linux_io
