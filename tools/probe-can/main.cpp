// probe-can: the CAN tool bus from the command line.
//   probe-can dump [--bus sim | sim:GROUP:PORT | IF] [--count N] [--timeout S] [--decode]
//   probe-can send [--bus ...] ID#DATA [--wait-reply S]
// dump prints every frame in candump's format; send puts one frame on the
// bus (a command to the probe, comms/can/README.md) and, with --wait-reply,
// prints the probe's reply frame and exits 0 when it is an ack.
#include <CLI/CLI.hpp>

#include <time.h>

#include <csignal>
#include <cstdio>
#include <memory>
#include <string>

#include "comms/can/tool_bus.hpp"
#include "hal/linux/can.hpp"
#include "hal/linux/sys.hpp"
#include "hal/sim/can_multicast.hpp"
#include "probe_can/format.hpp"
#include "probe/cli_number.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int) { g_stop = 1; }

int fail(const std::string& msg) {
  std::fprintf(stderr, "probe-can: %s\n", msg.c_str());
  return 2;
}

int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct Bus {
  std::unique_ptr<hal::sim::CanMulticastBus> sim;
  std::unique_ptr<hal::linux_io::LinuxCanBus> socketcan;
  hal::CanBus* bus = nullptr;
  std::string ifname;
};

bool open_bus(const std::string& spec, Bus& b, std::string& err) {
  if (hal::sim::is_can_sim_spec(spec)) {
    hal::sim::CanMulticastAddress a;
    if (!hal::sim::parse_can_sim_spec(spec, a, err)) return false;
    b.sim = hal::sim::CanMulticastBus::open(a, err);
    if (!b.sim) return false;
    b.bus = b.sim.get();
    b.ifname = "sim";
    return true;
  }
  hal::linux_io::CanConfig cfg;
  cfg.interface = spec;
  b.socketcan = hal::linux_io::LinuxCanBus::open(hal::linux_io::Sys::real(), cfg, err);
  if (!b.socketcan) return false;
  b.bus = b.socketcan.get();
  b.ifname = spec;
  return true;
}

// "  # telemetry az 123.45 inc 7.06 gtf 12.00 mtf 300.10" for frames of the tool bus.
std::string decode_note(const hal::CanFrame& f, uint8_t node) {
  char buf[160];
  auto angle = [](uint16_t c, char* out, size_t n) {
    if (c == canbus::kInvalidAngle) std::snprintf(out, n, "-");
    else std::snprintf(out, n, "%.2f", static_cast<double>(c) / 100.0);
  };
  canbus::Telemetry t;
  canbus::Status s;
  canbus::Reply r;
  if (canbus::decode(f, t, node)) {
    char a[16], i[16], g[16], m[16];
    angle(t.azimuth_cdeg, a, sizeof a);
    angle(t.inclination_cdeg, i, sizeof i);
    angle(t.gravity_toolface_cdeg, g, sizeof g);
    angle(t.magnetic_toolface_cdeg, m, sizeof m);
    std::snprintf(buf, sizeof buf, "  # telemetry az %s inc %s gtf %s mtf %s", a, i, g, m);
    return buf;
  }
  if (canbus::decode(f, s, node)) {
    std::snprintf(buf, sizeof buf, "  # status 0x%04X tick %u seq %u nacks %u", s.status, s.tick, s.sequence,
                  s.nacks);
    return buf;
  }
  if (canbus::decode(f, r, node)) {
    std::snprintf(buf, sizeof buf, "  # %s cmd 0x%02X seq %u result %u value %g",
                  r.result == canbus::Result::kOk ? "ack" : "nack", r.code, r.sequence,
                  static_cast<unsigned>(r.result), static_cast<double>(r.value));
    return buf;
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"probe-can: dump the CAN tool bus in candump's format, or send a command frame"};
  app.require_subcommand(1);
  std::string bus_spec = "sim";
  int count = 0;
  double timeout_s = 0.0;
  bool decode = false;
  int node = canbus::kDefaultNode;
  auto* dump = app.add_subcommand("dump", "print every frame on the bus (candump format)");
  dump->add_option("--bus", bus_spec, "sim (default group), sim:GROUP:PORT, or a SocketCAN interface");
  dump->add_option("--count", count, "exit after this many frames")->check(probe::cli::integer_in(0, 2147483647));
  dump->add_option("--timeout", timeout_s, "exit after this many seconds (0: run until SIGINT)")
      ->check(probe::cli::decimal_in(0.0, 30.0 * 86400.0));
  dump->add_flag("--decode", decode, "append the tool-bus meaning of the probe's frames");
  dump->add_option("--node", node, "probe node id for --decode (1..127)")->check(probe::cli::integer_in(1, 127));
  std::string frame_text;
  double wait_s = 0.0;
  auto* send = app.add_subcommand("send", "send one frame, e.g. 601#0101 (ping, sequence 1)");
  send->add_option("--bus", bus_spec, "sim (default group), sim:GROUP:PORT, or a SocketCAN interface");
  send->add_option("frame", frame_text, "ID#DATA in cansend's format")->required();
  send->add_option("--wait-reply", wait_s, "wait this many seconds for the probe's reply and print it")
      ->check(probe::cli::decimal_in(0.0, 3600.0));
  send->add_option("--node", node, "probe node id whose reply to wait for (1..127)")->check(probe::cli::integer_in(1, 127));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    return fail(std::string(e.what()) + " (see --help)");
  }
  const auto node_id = static_cast<uint8_t>(node);
  std::string err;
  Bus b;
  if (*send) {
    const auto frame = probe_can::parse_cansend(frame_text, err);
    if (!frame) return fail(err);
    if (!open_bus(bus_spec, b, err)) return fail(err);
    if (b.bus->send(*frame) != hal::Status::kOk) return fail("send on " + bus_spec + " failed");
    if (wait_s <= 0.0) return 0;
    const int64_t deadline = now_ns() + static_cast<int64_t>(wait_s * 1e9);
    while (now_ns() < deadline) {
      hal::CanFrame f;
      const int64_t left_us = (deadline - now_ns()) / 1000;
      if (b.bus->receive(f, static_cast<uint32_t>(left_us > 0 ? left_us : 0)) != hal::Status::kOk) continue;
      canbus::Reply r;
      if (!canbus::decode(f, r, node_id)) continue;
      if (frame->len >= 2 && (r.code != frame->data[0] || r.sequence != frame->data[1])) continue;
      std::printf("%s%s\n", probe_can::candump_line(b.ifname, f).c_str(), decode_note(f, node_id).c_str());
      return r.result == canbus::Result::kOk ? 0 : 1;
    }
    return fail("no reply from node " + std::to_string(node) + " within " + std::to_string(wait_s) + " s");
  }
  if (!open_bus(bus_spec, b, err)) return fail(err);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // one line per frame, as it arrives (pipes too)
  const int64_t deadline = timeout_s > 0.0 ? now_ns() + static_cast<int64_t>(timeout_s * 1e9) : INT64_MAX;
  int seen = 0;
  while (g_stop == 0 && (count == 0 || seen < count) && now_ns() < deadline) {
    hal::CanFrame f;
    int64_t wait_us = 100'000;  // wake up for signals and the deadline
    if (deadline != INT64_MAX && (deadline - now_ns()) / 1000 < wait_us) wait_us = (deadline - now_ns()) / 1000;
    if (wait_us < 0) wait_us = 0;
    if (b.bus->receive(f, static_cast<uint32_t>(wait_us)) != hal::Status::kOk) continue;
    std::printf("%s%s\n", probe_can::candump_line(b.ifname, f).c_str(), decode ? decode_note(f, node_id).c_str() : "");
    ++seen;
  }
  return 0;
}
