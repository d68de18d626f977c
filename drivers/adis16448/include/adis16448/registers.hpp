#pragma once
// ADIS16448 register map, bit fields, scale factors and timing, with the
// datasheet's names. Sources and disagreements: shared/reference/adis16448.md.
// Shared by the driver and the register-level simulated chip (hal/sim), so a
// name means the same thing on both sides of the bus.
#include <array>
#include <cstddef>
#include <cstdint>

namespace adis16448 {

/// Register addresses (byte address of the low byte; high byte at addr+1).
namespace reg {
inline constexpr uint8_t FLASH_CNT = 0x00;
inline constexpr uint8_t XGYRO_OUT = 0x04;
inline constexpr uint8_t YGYRO_OUT = 0x06;
inline constexpr uint8_t ZGYRO_OUT = 0x08;
inline constexpr uint8_t XACCL_OUT = 0x0A;
inline constexpr uint8_t YACCL_OUT = 0x0C;
inline constexpr uint8_t ZACCL_OUT = 0x0E;
inline constexpr uint8_t XMAGN_OUT = 0x10;
inline constexpr uint8_t YMAGN_OUT = 0x12;
inline constexpr uint8_t ZMAGN_OUT = 0x14;
inline constexpr uint8_t BARO_OUT = 0x16;
inline constexpr uint8_t TEMP_OUT = 0x18;
inline constexpr uint8_t XGYRO_OFF = 0x1A;
inline constexpr uint8_t YGYRO_OFF = 0x1C;
inline constexpr uint8_t ZGYRO_OFF = 0x1E;
inline constexpr uint8_t XACCL_OFF = 0x20;
inline constexpr uint8_t YACCL_OFF = 0x22;
inline constexpr uint8_t ZACCL_OFF = 0x24;
inline constexpr uint8_t XMAGN_HIC = 0x26;
inline constexpr uint8_t YMAGN_HIC = 0x28;
inline constexpr uint8_t ZMAGN_HIC = 0x2A;
inline constexpr uint8_t XMAGN_SIC = 0x2C;
inline constexpr uint8_t YMAGN_SIC = 0x2E;
inline constexpr uint8_t ZMAGN_SIC = 0x30;
inline constexpr uint8_t GPIO_CTRL = 0x32;
inline constexpr uint8_t MSC_CTRL = 0x34;
inline constexpr uint8_t SMPL_PRD = 0x36;
inline constexpr uint8_t SENS_AVG = 0x38;
inline constexpr uint8_t SEQ_CNT = 0x3A;
inline constexpr uint8_t DIAG_STAT = 0x3C;
inline constexpr uint8_t GLOB_CMD = 0x3E;
inline constexpr uint8_t ALM_MAG1 = 0x40;
inline constexpr uint8_t ALM_MAG2 = 0x42;
inline constexpr uint8_t ALM_SMPL1 = 0x44;
inline constexpr uint8_t ALM_SMPL2 = 0x46;
inline constexpr uint8_t ALM_CTRL = 0x48;
inline constexpr uint8_t LOT_ID1 = 0x52;
inline constexpr uint8_t LOT_ID2 = 0x54;
inline constexpr uint8_t PROD_ID = 0x56;
inline constexpr uint8_t SERIAL_NUM = 0x58;
/// One past the highest register byte address.
inline constexpr uint8_t kEnd = 0x5A;
}  // namespace reg

inline constexpr uint16_t kProdId = 0x4040;  ///< PROD_ID value (16448)

/// SPI command words.
namespace cmd {
/// Read: address in bits 14:8, bit 15 = 0; the value arrives on the next frame.
constexpr uint16_t read(uint8_t addr) { return static_cast<uint16_t>((addr & 0x7Fu) << 8); }
/// Write one byte: bit 15 = 1, address in bits 14:8, data in bits 7:0.
constexpr uint16_t write(uint8_t addr, uint8_t byte) {
  return static_cast<uint16_t>(0x8000u | ((addr & 0x7Fu) << 8) | byte);
}
inline constexpr uint16_t kBurst = 0x3E00;  ///< burst read (GLOB_CMD address, read)
}  // namespace cmd

/// MSC_CTRL bits (default 0x0006).
namespace msc_ctrl {
inline constexpr uint16_t kFlashTest = 1u << 11;   ///< self-clearing
inline constexpr uint16_t kSelfTest = 1u << 10;    ///< self-clearing
inline constexpr uint16_t kPercussion = 1u << 6;   ///< point of percussion alignment
inline constexpr uint16_t kBurstCrc = 1u << 4;     ///< append CRC-16 to the burst
inline constexpr uint16_t kDrEnable = 1u << 2;     ///< data-ready enable
inline constexpr uint16_t kDrActiveHigh = 1u << 1; ///< 1 = active high when data valid
inline constexpr uint16_t kDrDio2 = 1u << 0;       ///< 0 = DIO1, 1 = DIO2
inline constexpr uint16_t kDefault = 0x0006;
}  // namespace msc_ctrl

/// SMPL_PRD: bit 0 internal clock, bits 12:8 decimation D, rate = 819.2/2^D.
namespace smpl_prd {
inline constexpr uint16_t kInternalClock = 1u << 0;
inline constexpr unsigned kDecimationShift = 8;
inline constexpr uint16_t kDecimationMask = 0x1F00;
inline constexpr uint16_t kDefault = 0x0001;
constexpr uint16_t value(unsigned d) {
  return static_cast<uint16_t>(((d << kDecimationShift) & kDecimationMask) | kInternalClock);
}
constexpr unsigned decimation(uint16_t v) { return (v & kDecimationMask) >> kDecimationShift; }
}  // namespace smpl_prd

/// SENS_AVG: bits 10:8 gyro range (100 = ±1000, 010 = ±500, 001 = ±250 °/s),
/// bits 2:0 B (2^B-tap Bartlett filter). Default 0x0402.
namespace sens_avg {
inline constexpr uint16_t kRange1000 = 0x0400;
inline constexpr uint16_t kRange500 = 0x0200;
inline constexpr uint16_t kRange250 = 0x0100;
inline constexpr uint16_t kRangeMask = 0x0700;
inline constexpr uint16_t kFilterMask = 0x0007;
inline constexpr uint16_t kDefault = 0x0402;
}  // namespace sens_avg

/// GLOB_CMD bits.
namespace glob_cmd {
inline constexpr uint16_t kSoftwareReset = 1u << 7;
inline constexpr uint16_t kFlashUpdate = 1u << 3;
inline constexpr uint16_t kFactoryRestore = 1u << 1;  ///< family definition, unconfirmed on 16448
inline constexpr uint16_t kGyroBiasNull = 1u << 0;    ///< family definition, unconfirmed on 16448
}  // namespace glob_cmd

/// DIAG_STAT bits (1 = failure or active). PX4's 16448-specific meaning.
namespace diag {
inline constexpr uint16_t kZAcclSelfTest = 1u << 15;
inline constexpr uint16_t kYAcclSelfTest = 1u << 14;
inline constexpr uint16_t kXAcclSelfTest = 1u << 13;
inline constexpr uint16_t kGyroSelfTestMask = 0x1C00;  ///< bits 12..10; peers disagree on order
inline constexpr uint16_t kAcclSelfTestMask = 0xE000;
inline constexpr uint16_t kNewMagBaro = 1u << 7;       ///< status, not an error
inline constexpr uint16_t kFlashChecksum = 1u << 6;
inline constexpr uint16_t kSelfTestError = 1u << 5;
inline constexpr uint16_t kOverrange = 1u << 4;        ///< family-generic (LNX)
inline constexpr uint16_t kSpiFailure = 1u << 3;
inline constexpr uint16_t kFlashUpdateFail = 1u << 2;  ///< family-generic (LNX)
inline constexpr uint16_t kBaroTest = 1u << 1;
inline constexpr uint16_t kMagTest = 1u << 0;
/// Bits that mean something is wrong (everything but kNewMagBaro).
inline constexpr uint16_t kErrorMask = static_cast<uint16_t>(~kNewMagBaro);
}  // namespace diag

/// Scale factors (adis16448.md §2).
namespace scale {
inline constexpr float kGyroDpsPerLsb = 0.04f;
inline constexpr float kAcclGPerLsb = 1.0f / 1200.0f;     ///< 0.833 mg/LSB
inline constexpr float kMagnMgaussPerLsb = 0.1429f;      ///< 142.9 µgauss/LSB
inline constexpr float kBaroMbarPerLsb = 0.02f;          ///< BARO_OUT is unsigned
inline constexpr float kTempCPerLsb = 0.07386f;          ///< 12-bit two's complement
inline constexpr float kTempOffsetC = 31.0f;             ///< TEMP_OUT = 0 at 31 °C
/// Measurement ranges (outputs saturate here).
inline constexpr float kGyroRangeDps = 1000.0f;
inline constexpr float kAcclRangeG = 18.0f;
inline constexpr float kMagnRangeMgauss = 1900.0f;
}  // namespace scale

/// Timing limits, in the units of their names.
namespace timing {
inline constexpr uint32_t kPowerOnUs = 205'000;       ///< power-on start-up (PX4)
inline constexpr uint32_t kResetRecoveryUs = 90'000;  ///< after RST or GLOB_CMD reset
inline constexpr uint32_t kResetPulseUs = 10'000;     ///< RST held low (LNX, WPI)
inline constexpr uint32_t kSelfTestUs = 45'000;       ///< MSC_CTRL[10] self-test
inline constexpr uint32_t kStallUs = 40;              ///< between frames: peers 9..50 µs, ≥40 conservative
inline constexpr uint32_t kMaxSclkHz = 2'000'000;     ///< register access
inline constexpr uint32_t kMaxBurstSclkHz = 1'000'000;
inline constexpr double kInternalRateHz = 819.2;      ///< internal sample rate
}  // namespace timing

/// Burst frame: command word, DIAG_STAT, 11 data words, CRC = 14 frames.
namespace burst {
inline constexpr size_t kDataWords = 11;          ///< XGYRO_OUT .. TEMP_OUT
inline constexpr size_t kWords = 1 + 1 + kDataWords + 1;
static_assert(kWords * 16 == 224, "burst with CRC is 224 bits (PX4)");
/// Index in MISO of each field (MISO[0] answers the command frame).
inline constexpr size_t kDiag = 1;
inline constexpr size_t kGyro = 2;   ///< X, Y, Z
inline constexpr size_t kAccl = 5;   ///< X, Y, Z
inline constexpr size_t kMagn = 8;   ///< X, Y, Z
inline constexpr size_t kBaro = 11;
inline constexpr size_t kTemp = 12;
inline constexpr size_t kCrc = 13;
}  // namespace burst

/// The ADIS16448 burst CRC-16 over the 11 data words (XGYRO_OUT..TEMP_OUT).
/// Not stock X-25: register 0xFFFF, each word feeds its low byte then its high
/// byte, bits LSB first; the register shifts right and, when the old bit 0 XOR
/// the data bit is 1, is XORed with 0x1021 (not X-25's reflected 0x8408: that
/// gives 0xCBEB on ADI's vector). Then complement, swap the bytes, and compare
/// with the received word.
/// ADI's example vector gives 0x9AF4 (checked below).
/// This is the definition, one bit at a time; burst_crc below is the same
/// register four bits at a time (a test compares them on random bursts).
constexpr uint16_t burst_crc_bitwise(const uint16_t* words, size_t n) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < n; ++i) {
    const uint8_t bytes[2] = {static_cast<uint8_t>(words[i] & 0xFF),
                              static_cast<uint8_t>(words[i] >> 8)};
    for (uint8_t b : bytes) {
      for (int bit = 0; bit < 8; ++bit) {
        const bool mix = ((crc ^ (b >> bit)) & 1u) != 0;
        crc = static_cast<uint16_t>(crc >> 1);
        if (mix) crc = static_cast<uint16_t>(crc ^ 0x1021u);
      }
    }
  }
  crc = static_cast<uint16_t>(~crc);
  return static_cast<uint16_t>((crc << 8) | (crc >> 8));
}

namespace detail {
/// Four register steps at once. The register is linear over GF(2), and in
/// four right shifts only its low nibble (XOR the data nibble) reaches bit 0,
/// so four steps are crc >> 4 XOR a value of that nibble alone. A nibble
/// table (32 B) rather than a byte table (512 B): the M4 image is within
/// 4 KB of its flash budget, and 44 lookups per burst are already ~8x fewer
/// steps than 176 single bits (a bit loop costs 9 % of a host replay).
constexpr std::array<uint16_t, 16> make_crc_nibble_table() {
  std::array<uint16_t, 16> t{};
  for (unsigned v = 0; v < 16; ++v) {
    uint16_t crc = static_cast<uint16_t>(v);
    for (int bit = 0; bit < 4; ++bit) {
      const bool mix = (crc & 1u) != 0;
      crc = static_cast<uint16_t>(crc >> 1);
      if (mix) crc = static_cast<uint16_t>(crc ^ 0x1021u);
    }
    t[v] = crc;
  }
  return t;
}
inline constexpr std::array<uint16_t, 16> kCrcNibble = make_crc_nibble_table();
}  // namespace detail

/// The burst CRC as the driver and the simulated chip compute it.
constexpr uint16_t burst_crc(const uint16_t* words, size_t n) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < n; ++i) {
    // Low byte then high byte, each LSB first: the word's nibbles from bit 0 up.
    const uint16_t w = words[i];
    for (int shift = 0; shift < 16; shift += 4) {
      const unsigned nib = (crc ^ (w >> shift)) & 0xFu;
      crc = static_cast<uint16_t>((crc >> 4) ^ detail::kCrcNibble[nib]);
    }
  }
  crc = static_cast<uint16_t>(~crc);
  return static_cast<uint16_t>((crc << 8) | (crc >> 8));
}

namespace detail {
inline constexpr std::array<uint16_t, 11> kAdiExample = {
    0x000F, 0xFFF8, 0x000A, 0xFE41, 0xFFCC, 0x0456, 0x0227, 0xFDA3, 0xF412, 0xC13C, 0xFF6C};
}
static_assert(burst_crc(detail::kAdiExample.data(), detail::kAdiExample.size()) == 0x9AF4,
              "ADIS16448 burst CRC must match ADI's published example");
static_assert(burst_crc_bitwise(detail::kAdiExample.data(), detail::kAdiExample.size()) == 0x9AF4,
              "the bitwise definition must match ADI's published example");

}  // namespace adis16448
