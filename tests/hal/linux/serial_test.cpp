// LinuxSerialPort on REAL ptys (openpty), and its direction control against
// the fake kernel (ptys have no RS485 or modem lines: linux-hal.md §3).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/serial.h>
#include <pty.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "fake_gpio.hpp"
#include "fake_sys.hpp"
#include "hal/linux/serial.hpp"

using hal::linux_io::DirectionMode;
using hal::linux_io::LinuxSerialPort;
using hal::linux_io::SerialConfig;

namespace {

struct Pty {
  int master = -1;
  int slave = -1;
  std::string path;
  Pty() {
    char name[128] = {};
    if (::openpty(&master, &slave, name, nullptr, nullptr) == 0) path = name;
  }
  ~Pty() {
    if (master >= 0) ::close(master);
    if (slave >= 0) ::close(slave);
  }
  /// Read from the master side until `n` bytes or 1 s.
  std::vector<uint8_t> read_master(size_t n) {
    std::vector<uint8_t> out;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (out.size() < n && std::chrono::steady_clock::now() < end) {
      struct pollfd p {master, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      uint8_t buf[512];
      const ssize_t k = ::read(master, buf, sizeof buf);
      if (k > 0) out.insert(out.end(), buf, buf + k);
    }
    return out;
  }
};

std::unique_ptr<LinuxSerialPort> open_pty(const Pty& p, std::string& err, DirectionMode d = DirectionMode::kAuto,
                                          uint32_t baud = 115200) {
  SerialConfig c;
  c.path = p.path;
  c.baud = baud;
  c.direction = d;
  return LinuxSerialPort::open(hal::linux_io::Sys::real(), c, nullptr, err);
}

}  // namespace

TEST(LinuxSerialPty, RawModeFlagsAreActuallySet) {
  Pty p;
  ASSERT_FALSE(p.path.empty());
  // Dirty the line first with everything raw mode must undo, including what
  // cfmakeraw leaves alone (CRTSCTS, CSTOPB, IXOFF: linux-hal.md §3).
  struct termios d {};
  ASSERT_EQ(::tcgetattr(p.slave, &d), 0);
  d.c_cflag |= CRTSCTS | CSTOPB | PARENB;
  d.c_iflag |= IXOFF | IXON | ICRNL;
  d.c_lflag |= ICANON | ECHO | ISIG | IEXTEN;
  d.c_oflag |= OPOST;
  ASSERT_EQ(::tcsetattr(p.slave, TCSANOW, &d), 0);

  std::string err;
  auto port = open_pty(p, err);
  ASSERT_TRUE(port) << err;
  struct termios t {};
  ASSERT_EQ(::tcgetattr(port->fd(), &t), 0);
  EXPECT_EQ(t.c_cflag & CRTSCTS, 0u);
  EXPECT_EQ(t.c_cflag & CSTOPB, 0u);
  EXPECT_EQ(t.c_cflag & PARENB, 0u);
  EXPECT_EQ(t.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
  EXPECT_EQ(t.c_cflag & (CLOCAL | CREAD), static_cast<tcflag_t>(CLOCAL | CREAD));
  EXPECT_EQ(t.c_iflag & (IXOFF | IXON | ICRNL | INLCR | IGNCR | ISTRIP | BRKINT), 0u);
  EXPECT_EQ(t.c_lflag & (ICANON | ECHO | ISIG | IEXTEN), 0u);
  EXPECT_EQ(t.c_oflag & OPOST, 0u);
  EXPECT_EQ(t.c_cc[VMIN], 0);
  EXPECT_EQ(t.c_cc[VTIME], 0);
  EXPECT_EQ(::cfgetospeed(&t), static_cast<speed_t>(B115200));
  EXPECT_EQ(::cfgetispeed(&t), static_cast<speed_t>(B115200));
  const int fl = ::fcntl(port->fd(), F_GETFL);
  EXPECT_NE(fl & O_NONBLOCK, 0);
  EXPECT_EQ(fl & O_ACCMODE, O_RDWR);
  EXPECT_NE(::fcntl(port->fd(), F_GETFD) & FD_CLOEXEC, 0);
}

TEST(LinuxSerialPty, EveryByteValuePassesBothWaysUntranslated) {
  Pty p;
  std::string err;
  auto port = open_pty(p, err);
  ASSERT_TRUE(port) << err;
  std::vector<uint8_t> all(256);
  for (int i = 0; i < 256; ++i) all[static_cast<size_t>(i)] = static_cast<uint8_t>(i);

  size_t written = 0;
  ASSERT_EQ(port->write(all.data(), all.size(), written), hal::Status::kOk);
  EXPECT_EQ(written, all.size());
  EXPECT_EQ(p.read_master(256), all);  // no \n→\r\n, no 0x7F/0x03/0x11 handling

  ASSERT_EQ(::write(p.master, all.data(), all.size()), 256);
  std::vector<uint8_t> got;
  for (int tries = 0; tries < 100 && got.size() < 256; ++tries) {
    uint8_t buf[300];
    size_t n = 0;
    const hal::Status s = port->read(buf, sizeof buf, n, 100'000);
    if (s == hal::Status::kOk) got.insert(got.end(), buf, buf + n);
  }
  EXPECT_EQ(got, all);
  EXPECT_EQ(port->counters().bytes_read, 256u);
  EXPECT_EQ(port->counters().bytes_written, 256u);
}

TEST(LinuxSerialPty, ReadTimesOutWithNothingArriving) {
  Pty p;
  std::string err;
  auto port = open_pty(p, err);
  ASSERT_TRUE(port) << err;
  uint8_t buf[16];
  size_t n = 99;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(port->read(buf, sizeof buf, n, 20'000), hal::Status::kTimeout);
  const auto dt = std::chrono::steady_clock::now() - t0;
  EXPECT_EQ(n, 0u);
  EXPECT_GE(dt, std::chrono::milliseconds(19));
  EXPECT_LT(dt, std::chrono::seconds(2));
  // Timeout 0 polls and returns at once.
  EXPECT_EQ(port->read(buf, sizeof buf, n, 0), hal::Status::kTimeout);
}

TEST(LinuxSerialPty, Rs485IoctlsFailWithEnottySoNoneIsChosenAndReported) {
  Pty p;
  std::string err;
  auto port = open_pty(p, err);
  ASSERT_TRUE(port) << err;
  EXPECT_EQ(port->direction(), DirectionMode::kNone);
  EXPECT_EQ(port->description(),
            p.path + " 115200 8N1 raw, direction: none (TIOCGRS485: Inappropriate ioctl for device; TIOCMGET: "
                     "Inappropriate ioctl for device): auto-direction transceiver or pty");
  EXPECT_EQ(port->description().find('\n'), std::string::npos);
  EXPECT_EQ(port->set_direction(hal::SerialDirection::kTransmit), hal::Status::kOk);  // no-op
  EXPECT_EQ(port->set_direction(hal::SerialDirection::kReceive), hal::Status::kOk);
}

TEST(LinuxSerialPty, AskingForKernelOrRtsModeOnAPtyFailsClearly) {
  Pty p;
  std::string err;
  EXPECT_FALSE(open_pty(p, err, DirectionMode::kKernelRs485));
  EXPECT_EQ(err, p.path + ": kernel RS485 unavailable: TIOCGRS485: Inappropriate ioctl for device");
  EXPECT_FALSE(open_pty(p, err, DirectionMode::kRtsToggle));
  EXPECT_EQ(err, p.path + ": RTS direction control unavailable: TIOCMGET: Inappropriate ioctl for device");
}

TEST(LinuxSerialPty, EverySupportedRateIsSetAndUnsupportedOnesAreNamed) {
  Pty p;
  for (uint32_t baud : hal::linux_io::kSupportedBauds) {
    std::string err;
    auto port = open_pty(p, err, DirectionMode::kNone, baud);
    ASSERT_TRUE(port) << err;
    struct termios t {};
    ASSERT_EQ(::tcgetattr(port->fd(), &t), 0);
    speed_t want;
    ASSERT_TRUE(hal::linux_io::baud_to_speed(baud, want));
    EXPECT_EQ(::cfgetospeed(&t), want) << baud;
  }
  std::string err;
  EXPECT_FALSE(open_pty(p, err, DirectionMode::kNone, 12345));
  EXPECT_EQ(err, p.path + ": baud 12345 is not supported (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)");
}

TEST(LinuxSerialPty, WriteNeverBlocksAndReportsWhatTheKernelTook) {
  Pty p;
  std::string err;
  auto port = open_pty(p, err);
  ASSERT_TRUE(port) << err;
  std::vector<uint8_t> chunk(4096, 0x55);
  size_t total = 0;
  bool short_write = false;
  for (int i = 0; i < 1000 && !short_write; ++i) {  // nobody reads the master
    size_t w = 0;
    ASSERT_EQ(port->write(chunk.data(), chunk.size(), w), hal::Status::kOk);
    total += w;
    short_write = w < chunk.size();
  }
  EXPECT_TRUE(short_write) << "the pty took " << total << " bytes without pushing back";
  EXPECT_GT(port->counters().writes_short, 0u);
}

TEST(LinuxSerialPty, MissingDeviceAndNonTerminalAreOneLine) {
  std::string err;
  SerialConfig c;
  c.path = "/dev/ttyNOPE9";
  EXPECT_FALSE(LinuxSerialPort::open(hal::linux_io::Sys::real(), c, nullptr, err));
  EXPECT_EQ(err, "/dev/ttyNOPE9: No such file or directory");
  c.path = "/dev/null";
  EXPECT_FALSE(LinuxSerialPort::open(hal::linux_io::Sys::real(), c, nullptr, err));
  EXPECT_EQ(err, "/dev/null: tcgetattr: Inappropriate ioctl for device (not a terminal?)");
}

// ---- direction control against the fake kernel ------------------------------

namespace {

SerialConfig fake_cfg(DirectionMode d) {
  SerialConfig c;
  c.path = "/dev/ttyS1";
  c.direction = d;
  c.rts_delay_before_send_ms = 2;
  c.rts_delay_after_send_ms = 3;
  return c;
}

std::vector<std::string> names_after(const fake::Sys& sys, size_t from) {
  std::vector<std::string> v;
  for (size_t i = from; i < sys.calls.size(); ++i) {
    const auto& c = sys.calls[i];
    std::string n = c.name;
    if (c.name == "ioctl") {
      n = c.request == TIOCMBIS ? "TIOCMBIS" : c.request == TIOCMBIC ? "TIOCMBIC" : "ioctl";
      if ((c.request == TIOCMBIS || c.request == TIOCMBIC)) n += "(RTS)";
    }
    v.push_back(n);
  }
  return v;
}

}  // namespace

TEST(LinuxSerialFake, OpenCallsInOrderWithTheRightFlags) {
  fake::Sys sys;
  std::string err;
  auto port = LinuxSerialPort::open(sys, fake_cfg(DirectionMode::kNone), nullptr, err);
  ASSERT_TRUE(port) << err;
  ASSERT_GE(sys.calls.size(), 5u);
  EXPECT_EQ(sys.calls[0].name, "open");
  EXPECT_EQ(sys.calls[0].request, static_cast<unsigned long>(O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK));
  EXPECT_EQ(sys.calls[1].name, "tcgetattr");
  EXPECT_EQ(sys.calls[2].name, "tcsetattr");
  EXPECT_EQ(sys.calls[3].name, "tcgetattr");  // read back
  EXPECT_EQ(sys.calls[4].name, "tcflush");
  EXPECT_EQ(port->description(), "/dev/ttyS1 115200 8N1 raw, direction: none (configured: auto-direction transceiver)");
}

TEST(LinuxSerialFake, KernelRs485IsSetWithEnabledRtsOnSendAndReadBack) {
  fake::Sys sys;
  std::string err;
  auto port = LinuxSerialPort::open(sys, fake_cfg(DirectionMode::kAuto), nullptr, err);
  ASSERT_TRUE(port) << err;
  EXPECT_EQ(port->direction(), DirectionMode::kKernelRs485);
  std::vector<unsigned long> rs;
  const fake::Call* set = nullptr;
  for (const auto& c : sys.calls) {
    if (c.name != "ioctl") continue;
    rs.push_back(c.request);
    if (c.request == TIOCSRS485) set = &c;
  }
  EXPECT_EQ(rs, (std::vector<unsigned long>{TIOCGRS485, TIOCSRS485, TIOCGRS485}));
  ASSERT_NE(set, nullptr);
  ASSERT_EQ(set->bytes.size(), sizeof(serial_rs485));
  serial_rs485 sent;
  std::memcpy(&sent, set->bytes.data(), sizeof sent);
  EXPECT_EQ(sent.flags, static_cast<uint32_t>(SER_RS485_ENABLED | SER_RS485_RTS_ON_SEND));
  EXPECT_EQ(sent.delay_rts_before_send, 2u);  // milliseconds
  EXPECT_EQ(sent.delay_rts_after_send, 3u);
  EXPECT_EQ(port->description(),
            "/dev/ttyS1 115200 8N1 raw, direction: kernel RS485 (RTS high while sending, delays 2/3 ms)");
  // The kernel turns around by itself: set_direction touches nothing.
  const size_t n = sys.calls.size();
  EXPECT_EQ(port->set_direction(hal::SerialDirection::kTransmit), hal::Status::kOk);
  EXPECT_EQ(port->set_direction(hal::SerialDirection::kReceive), hal::Status::kOk);
  EXPECT_EQ(sys.calls.size(), n);
}

TEST(LinuxSerialFake, ActiveLowDeUsesRtsAfterSend) {
  fake::Sys sys;
  auto cfg = fake_cfg(DirectionMode::kKernelRs485);
  cfg.de_active_low = true;
  std::string err;
  auto port = LinuxSerialPort::open(sys, cfg, nullptr, err);
  ASSERT_TRUE(port) << err;
  EXPECT_EQ(sys.rs485.flags, static_cast<uint32_t>(SER_RS485_ENABLED | SER_RS485_RTS_AFTER_SEND));
}

TEST(LinuxSerialFake, KernelThatDropsEnabledOnReadBackFallsBackToRts) {
  fake::Sys sys;
  sys.rs485_sanitize_clear = SER_RS485_ENABLED;
  std::string err;
  auto port = LinuxSerialPort::open(sys, fake_cfg(DirectionMode::kAuto), nullptr, err);
  ASSERT_TRUE(port) << err;
  EXPECT_EQ(port->direction(), DirectionMode::kRtsToggle);
  EXPECT_EQ(port->description(),
            "/dev/ttyS1 115200 8N1 raw, direction: RTS toggled by the driver (kernel RS485: TIOCSRS485 not "
            "applied (flags read back 0x02))");
}

TEST(LinuxSerialFake, RtsToggleWrapsWriteAndDrainsBeforeTurningAround) {
  fake::Sys sys;
  sys.ioctl_errno[TIOCGRS485] = ENOTTY;  // a USB adapter without RS485
  sys.modem_bits = TIOCM_RTS;
  std::string err;
  auto port = LinuxSerialPort::open(sys, fake_cfg(DirectionMode::kAuto), nullptr, err);
  ASSERT_TRUE(port) << err;
  ASSERT_EQ(port->direction(), DirectionMode::kRtsToggle);
  EXPECT_EQ(sys.modem_bits & TIOCM_RTS, 0);  // opened in receive
  const size_t from = sys.calls.size();
  const uint8_t a[2] = {0xAA, 0x55};
  size_t w = 0;
  ASSERT_EQ(port->write(a, 2, w), hal::Status::kOk);
  ASSERT_EQ(port->write(a, 2, w), hal::Status::kOk);
  EXPECT_EQ(sys.modem_bits & TIOCM_RTS, TIOCM_RTS);
  ASSERT_EQ(port->set_direction(hal::SerialDirection::kReceive), hal::Status::kOk);
  EXPECT_EQ(sys.modem_bits & TIOCM_RTS, 0);
  EXPECT_EQ(names_after(sys, from),
            (std::vector<std::string>{"TIOCMBIS(RTS)", "write", "write", "tcdrain", "TIOCMBIC(RTS)"}));
  EXPECT_EQ(sys.writes.back(), (std::vector<uint8_t>{0xAA, 0x55}));
}

TEST(LinuxSerialFake, GpioDeLineFollowsTheDirection) {
  fake::Clock clock;
  fake::Gpio gpio(clock);
  auto chip = gpio.open_chip("gpiochip0");
  fake::Sys sys;
  std::string err;
  auto port =
      LinuxSerialPort::open(sys, fake_cfg(DirectionMode::kGpio), chip->request_output(5, "de", 0), err);
  ASSERT_TRUE(port) << err;
  EXPECT_EQ(port->direction(), DirectionMode::kGpio);
  const size_t from = sys.calls.size();
  const uint8_t a[1] = {0x42};
  size_t w = 0;
  ASSERT_EQ(port->write(a, 1, w), hal::Status::kOk);
  ASSERT_EQ(port->set_direction(hal::SerialDirection::kReceive), hal::Status::kOk);
  // initial (request) 0, open → receive 0, write → 1, turnaround → 0
  EXPECT_EQ(gpio.outputs[5]->values, (std::vector<int>{0, 0, 1, 0}));
  EXPECT_EQ(names_after(sys, from), (std::vector<std::string>{"write", "tcdrain"}));
}

TEST(LinuxSerialFake, WriteTakesWhatTheKernelAccepts) {
  fake::Sys sys;
  std::string err;
  auto port = LinuxSerialPort::open(sys, fake_cfg(DirectionMode::kNone), nullptr, err);
  ASSERT_TRUE(port) << err;
  const uint8_t d[5] = {1, 2, 3, 4, 5};
  size_t w = 99;
  sys.write_accept = 3;
  EXPECT_EQ(port->write(d, 5, w), hal::Status::kOk);
  EXPECT_EQ(w, 3u);
  sys.write_accept = 0;  // EAGAIN
  EXPECT_EQ(port->write(d, 5, w), hal::Status::kOk);
  EXPECT_EQ(w, 0u);
  EXPECT_EQ(port->counters().writes_short, 2u);
}
