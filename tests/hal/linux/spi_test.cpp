// LinuxSpiDevice against the fake kernel: the exact spi_ioc_transfer arrays.
#include <fcntl.h>
#include <gtest/gtest.h>

#include "fake_sys.hpp"
#include "hal/linux/spi.hpp"

using hal::linux_io::LinuxSpiDevice;
using hal::linux_io::SpiConfig;

namespace {

constexpr const char* kDev = "/dev/spidev0.0";

struct Rig {
  fake::Clock clock;
  fake::Sys sys{&clock};
  std::unique_ptr<LinuxSpiDevice> dev;
  std::string err;
  explicit Rig(uint32_t bufsiz_file = 0) {
    if (bufsiz_file != 0) sys.files["/sys/module/spidev/parameters/bufsiz"] = std::to_string(bufsiz_file) + "\n";
  }
  bool open(uint32_t max_hz = 2'000'000) {
    SpiConfig c;
    c.path = kDev;
    c.chip_select = 1;
    c.max_speed_hz = max_hz;
    dev = LinuxSpiDevice::open(sys, clock, c, err);
    return dev != nullptr;
  }
};

std::vector<uint8_t> bytes(std::initializer_list<int> b) {
  std::vector<uint8_t> v;
  for (int x : b) v.push_back(static_cast<uint8_t>(x));
  return v;
}

void expect_clean(const spi_ioc_transfer& x) {
  // memset first: no stray fields (linux-hal.md §1, the mav_imu bug).
  EXPECT_EQ(x.tx_nbits, 0);
  EXPECT_EQ(x.rx_nbits, 0);
  EXPECT_EQ(x.word_delay_usecs, 0);
  EXPECT_EQ(x.pad, 0);
  EXPECT_EQ(x.bits_per_word, 8);
  EXPECT_NE(x.tx_buf, 0u);
  EXPECT_NE(x.rx_buf, 0u);
}

}  // namespace

TEST(LinuxSpi, OpenConfiguresModeBitsSpeedAndReadsThemBack) {
  Rig r;
  ASSERT_TRUE(r.open()) << r.err;
  ASSERT_FALSE(r.sys.calls.empty());
  const auto& open_call = r.sys.calls[0];
  EXPECT_EQ(open_call.name, "open");
  EXPECT_EQ(open_call.path, kDev);
  EXPECT_EQ(open_call.request, static_cast<unsigned long>(O_RDWR | O_CLOEXEC));
  const std::vector<unsigned long> want = {SPI_IOC_WR_MODE,          SPI_IOC_RD_MODE,        SPI_IOC_WR_BITS_PER_WORD,
                                           SPI_IOC_RD_BITS_PER_WORD, SPI_IOC_WR_MAX_SPEED_HZ, SPI_IOC_RD_MAX_SPEED_HZ};
  EXPECT_EQ(r.sys.ioctl_requests(), want);
  EXPECT_EQ(r.sys.spi_mode, SPI_MODE_3);
  EXPECT_EQ(r.sys.spi_bits, 8);
  EXPECT_EQ(r.sys.spi_speed, 2'000'000u);
  EXPECT_EQ(r.dev->chip_select(), 1);
  EXPECT_EQ(r.dev->bufsiz(), 4096u);  // sysfs absent: spidev's default
}

TEST(LinuxSpi, RegisterReadIsOneMessageOfTwoByteFramesWithStallAndNoCsChangeOnTheLast) {
  Rig r;
  ASSERT_TRUE(r.open()) << r.err;
  // The driver's PROD_ID read: read(0x56) twice, then a dummy; the reply of
  // each arrives in the next frame (adis16448.md §4).
  r.sys.miso = {0x00, 0x00, 0x40, 0x40, 0x40, 0x40};
  const uint16_t mosi[3] = {0x5600, 0x5600, 0x5000};
  uint16_t miso[3] = {0xDEAD, 0xDEAD, 0xDEAD};
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = 3;
  t.clock_hz = 2'000'000;
  t.stall_us = 40;
  ASSERT_EQ(r.dev->transfer(t), hal::Status::kOk) << r.dev->last_error();
  ASSERT_EQ(r.sys.spi_messages.size(), 1u);
  const auto& m = r.sys.spi_messages[0];
  ASSERT_EQ(m.xfers.size(), 3u);
  const uint8_t cs_change[3] = {1, 1, 0};
  const uint16_t delay[3] = {40, 40, 0};
  for (size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(m.xfers[i].len, 2u);
    EXPECT_EQ(m.xfers[i].speed_hz, 2'000'000u);
    EXPECT_EQ(m.xfers[i].cs_change, cs_change[i]);
    EXPECT_EQ(m.xfers[i].delay_usecs, delay[i]);
    expect_clean(m.xfers[i]);
  }
  EXPECT_EQ(m.tx[0], bytes({0x56, 0x00}));  // MSB first
  EXPECT_EQ(m.tx[1], bytes({0x56, 0x00}));
  EXPECT_EQ(m.tx[2], bytes({0x50, 0x00}));
  EXPECT_EQ(miso[0], 0x0000);
  EXPECT_EQ(miso[1], 0x4040);
  EXPECT_EQ(miso[2], 0x4040);
}

TEST(LinuxSpi, RegisterWriteIsASingleTransferThatReleasesCs) {
  Rig r;
  ASSERT_TRUE(r.open()) << r.err;
  const uint16_t mosi[1] = {0xB601};  // SMPL_PRD low byte = 0x01 (0x80 | 0x36)
  uint16_t miso[1] = {};
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = 1;
  t.clock_hz = 2'000'000;
  t.stall_us = 40;
  ASSERT_EQ(r.dev->transfer(t), hal::Status::kOk);
  ASSERT_EQ(r.sys.spi_messages.size(), 1u);
  const auto& m = r.sys.spi_messages[0];
  ASSERT_EQ(m.xfers.size(), 1u);
  // The single-transfer trap: cs_change on the only transfer would leave CS
  // asserted after the message (linux-hal.md §1).
  EXPECT_EQ(m.xfers[0].cs_change, 0);
  EXPECT_EQ(m.xfers[0].delay_usecs, 0);
  EXPECT_EQ(m.xfers[0].len, 2u);
  EXPECT_EQ(m.xfers[0].speed_hz, 2'000'000u);
  expect_clean(m.xfers[0]);
  EXPECT_EQ(m.tx[0], bytes({0xB6, 0x01}));
}

TEST(LinuxSpi, FourteenWordBurstIsOneTransferOf28BytesAtBurstSpeed) {
  Rig r;
  ASSERT_TRUE(r.open()) << r.err;
  uint16_t mosi[14] = {0x3E00};
  uint16_t miso[14] = {};
  for (int i = 0; i < 28; ++i) r.sys.miso.push_back(static_cast<uint8_t>(0xA0 + i));
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = 14;
  t.clock_hz = 1'000'000;
  t.stall_us = 40;
  t.hold_cs = true;
  ASSERT_EQ(r.dev->transfer(t), hal::Status::kOk);
  ASSERT_EQ(r.sys.spi_messages.size(), 1u);
  const auto& m = r.sys.spi_messages[0];
  ASSERT_EQ(m.xfers.size(), 1u);
  EXPECT_EQ(m.xfers[0].len, 28u);
  EXPECT_EQ(m.xfers[0].speed_hz, 1'000'000u);
  EXPECT_EQ(m.xfers[0].cs_change, 0);
  EXPECT_EQ(m.xfers[0].delay_usecs, 0);
  expect_clean(m.xfers[0]);
  std::vector<uint8_t> want_tx(28, 0);
  want_tx[0] = 0x3E;
  EXPECT_EQ(m.tx[0], want_tx);
  for (int i = 0; i < 14; ++i) {
    const int hi = 0xA0 + 2 * i;
    EXPECT_EQ(miso[i], static_cast<uint16_t>((hi << 8) | (hi + 1))) << i;
  }
}

TEST(LinuxSpi, StallIsKeptAfterTheLastFrameByTheClock) {
  Rig r;
  ASSERT_TRUE(r.open()) << r.err;
  const uint16_t mosi[1] = {0x5600};
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.words = 1;
  t.stall_us = 40;
  ASSERT_EQ(r.dev->transfer(t), hal::Status::kOk);
  ASSERT_EQ(r.dev->transfer(t), hal::Status::kOk);  // immediately: must wait
  ASSERT_EQ(r.sys.spi_messages.size(), 2u);
  // The fake ioctl takes 20 µs; the next one may start 40 µs after it returned.
  const int64_t first_end = r.sys.spi_messages[0].t_ns + 20'000;
  EXPECT_GE(r.sys.spi_messages[1].t_ns - first_end, 40'000);
  EXPECT_EQ(r.clock.delays_us, std::vector<uint32_t>{40});
  // Enough time already passed: no wait.
  r.clock.t_ns += 100'000;
  ASSERT_EQ(r.dev->transfer(t), hal::Status::kOk);
  EXPECT_EQ(r.clock.delays_us.size(), 1u);
}

TEST(LinuxSpi, SpeedIsClampedToTheConfiguredMaximum) {
  Rig r;
  ASSERT_TRUE(r.open(1'000'000)) << r.err;
  const uint16_t mosi[1] = {0};
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.words = 1;
  t.clock_hz = 2'000'000;
  ASSERT_EQ(r.dev->transfer(t), hal::Status::kOk);
  t.clock_hz = 0;
  ASSERT_EQ(r.dev->transfer(t), hal::Status::kOk);
  t.clock_hz = 500'000;
  ASSERT_EQ(r.dev->transfer(t), hal::Status::kOk);
  EXPECT_EQ(r.sys.spi_messages[0].xfers[0].speed_hz, 1'000'000u);
  EXPECT_EQ(r.sys.spi_messages[1].xfers[0].speed_hz, 1'000'000u);
  EXPECT_EQ(r.sys.spi_messages[2].xfers[0].speed_hz, 500'000u);
}

TEST(LinuxSpi, ModeReadBackMismatchFailsTheOpenWithOneLine) {
  Rig r;
  r.sys.spi_mode_readback_override = 0;
  EXPECT_FALSE(r.open());
  EXPECT_EQ(r.err, "/dev/spidev0.0: SPI mode read back 0x00, wanted 0x03 (SPI_MODE_3)");
  EXPECT_EQ(r.sys.closed.size(), 1u);  // the fd is not leaked
}

TEST(LinuxSpi, SpeedReadBackMismatchFailsTheOpen) {
  Rig r;
  r.sys.spi_speed_readback_override = 1'000'000;
  EXPECT_FALSE(r.open());
  EXPECT_EQ(r.err, "/dev/spidev0.0: max speed read back 1000000 Hz, wanted 2000000 Hz");
}

TEST(LinuxSpi, OpenErrorsNameTheDeviceAndTheErrno) {
  {
    Rig r;
    r.sys.open_errno[kDev] = ENOENT;
    EXPECT_FALSE(r.open());
    EXPECT_EQ(r.err, "/dev/spidev0.0: No such file or directory");
  }
  {
    Rig r;
    r.sys.open_errno[kDev] = EACCES;
    EXPECT_FALSE(r.open());
    EXPECT_EQ(r.err, "/dev/spidev0.0: Permission denied");
  }
  {
    Rig r;
    r.sys.ioctl_errno[SPI_IOC_WR_MODE] = EINVAL;
    EXPECT_FALSE(r.open());
    EXPECT_EQ(r.err, "/dev/spidev0.0: SPI_IOC_WR_MODE: Invalid argument");
  }
}

TEST(LinuxSpi, IoctlFailureIsBusErrorWithErrnoRecorded) {
  Rig r;
  ASSERT_TRUE(r.open()) << r.err;
  r.sys.ioctl_errno[SPI_IOC_MESSAGE(2)] = ETIMEDOUT;
  const uint16_t mosi[2] = {0x5600, 0x5600};
  uint16_t miso[2];
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = 2;
  EXPECT_EQ(r.dev->transfer(t), hal::Status::kBusError);
  EXPECT_EQ(r.dev->last_errno(), ETIMEDOUT);
  EXPECT_EQ(r.dev->last_error(), "/dev/spidev0.0: SPI_IOC_MESSAGE(2): Connection timed out");
  EXPECT_EQ(r.dev->counters().errors, 1u);
  // A later success clears the errno.
  r.sys.ioctl_errno.clear();
  EXPECT_EQ(r.dev->transfer(t), hal::Status::kOk);
  EXPECT_EQ(r.dev->last_errno(), 0);
}

TEST(LinuxSpi, MessagesAboveBufsizAreSplitAtFrameBoundariesWithTheStallBetween) {
  Rig r(8);  // bufsiz 8 bytes: 4 frames per message
  ASSERT_TRUE(r.open()) << r.err;
  EXPECT_EQ(r.dev->bufsiz(), 8u);
  uint16_t mosi[10];
  uint16_t miso[10];
  for (int i = 0; i < 10; ++i) {
    mosi[i] = static_cast<uint16_t>(0x0100 * (i + 1) + i);
    r.sys.miso.push_back(static_cast<uint8_t>(i));
    r.sys.miso.push_back(static_cast<uint8_t>(0x80 + i));
  }
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.miso = miso;
  t.words = 10;
  t.stall_us = 25;
  ASSERT_EQ(r.dev->transfer(t), hal::Status::kOk);
  ASSERT_EQ(r.sys.spi_messages.size(), 3u);
  const size_t sizes[3] = {4, 4, 2};
  size_t w = 0;
  for (size_t k = 0; k < 3; ++k) {
    const auto& m = r.sys.spi_messages[k];
    ASSERT_EQ(m.xfers.size(), sizes[k]);
    for (size_t i = 0; i < m.xfers.size(); ++i, ++w) {
      const bool last = i + 1 == m.xfers.size();
      EXPECT_EQ(m.xfers[i].cs_change, last ? 0 : 1);
      EXPECT_EQ(m.xfers[i].delay_usecs, last ? 0 : 25);
      EXPECT_EQ(m.tx[i], bytes({static_cast<int>(mosi[w] >> 8), static_cast<int>(mosi[w] & 0xFF)}));
    }
    if (k > 0) {
      EXPECT_GE(m.t_ns - (r.sys.spi_messages[k - 1].t_ns + 20'000), 25'000);
    }
  }
  for (int i = 0; i < 10; ++i) EXPECT_EQ(miso[i], static_cast<uint16_t>((i << 8) | (0x80 + i)));
}

TEST(LinuxSpi, BurstAboveBufsizIsRejectedWithoutTouchingTheBus) {
  Rig r(8);
  ASSERT_TRUE(r.open()) << r.err;
  uint16_t mosi[5] = {0x3E00};
  hal::SpiTransfer t;
  t.mosi = mosi;
  t.words = 5;
  t.hold_cs = true;
  EXPECT_EQ(r.dev->transfer(t), hal::Status::kInvalidArgument);
  EXPECT_TRUE(r.sys.spi_messages.empty());
}

TEST(LinuxSpi, LargeBufsizIsCappedByTheIoctlSizeField) {
  Rig r(65536);
  ASSERT_TRUE(r.open()) << r.err;
  std::vector<uint16_t> mosi(600, 0x1234);
  hal::SpiTransfer t;
  t.mosi = mosi.data();
  t.words = mosi.size();
  ASSERT_EQ(r.dev->transfer(t), hal::Status::kOk);
  ASSERT_EQ(r.sys.spi_messages.size(), 2u);
  EXPECT_EQ(r.sys.spi_messages[0].xfers.size(), LinuxSpiDevice::kMaxTransfersPerMessage);
  EXPECT_EQ(LinuxSpiDevice::kMaxTransfersPerMessage, 511u);
  EXPECT_EQ(r.sys.spi_messages[1].xfers.size(), 600u - 511u);
}
