#pragma once
// Modbus RTU slave: the request parser and responder (MODBUS Application
// Protocol V1.1b3 §6 function codes, §7 exception codes; Modbus over Serial
// Line V1.02 §2 for addressing and broadcast).
//
// More: comms/modbus/README.md "Header notes", slave.hpp.
#include <cstddef>
#include <cstdint>

#include "comms/modbus/rtu_framer.hpp"

namespace modbus {

enum class FunctionCode : uint8_t {
  kReadHoldingRegisters = 0x03,
  kReadInputRegisters = 0x04,
  kWriteSingleRegister = 0x06,
  kDiagnostics = 0x08,
  kWriteMultipleRegisters = 0x10,
};

enum class Exception : uint8_t {
  kNone = 0,
  kIllegalFunction = 0x01,
  kIllegalDataAddress = 0x02,
  kIllegalDataValue = 0x03,
  kSlaveDeviceFailure = 0x04,
};

inline constexpr uint8_t kBroadcastAddress = 0;
inline constexpr uint8_t kMinSlaveAddress = 1;
inline constexpr uint8_t kMaxSlaveAddress = 247;
inline constexpr uint16_t kMaxReadQuantity = 125;   ///< §6.3: 0x007D
inline constexpr uint16_t kMaxWriteQuantity = 123;  ///< §6.12: 0x007B

/// The slave's registers. Addresses are PDU addresses (0-based).
class RegisterBank {
 protected:
  ~RegisterBank() = default;

 public:
  /// Read `n` input (FC 04) or holding (FC 03) registers from `addr`;
  /// kIllegalDataAddress when any of them is not mapped.
  virtual Exception read_input(uint16_t addr, uint16_t n, uint16_t* out) const = 0;
  virtual Exception read_holding(uint16_t addr, uint16_t n, uint16_t* out) const = 0;
  /// Write `n` holding registers, all or nothing: kIllegalDataAddress when
  /// any is not writable, kIllegalDataValue when any value is refused; then
  /// nothing changes.
  virtual Exception write_holding(uint16_t addr, uint16_t n, const uint16_t* values) = 0;
  /// The slave address now in effect (1..247).
  virtual uint8_t slave_address() const = 0;
};

struct SlaveCounters {
  uint32_t slave_messages = 0;   ///< addressed to us or broadcast (§6.8.1 sub 0x0E)
  uint32_t no_response = 0;      ///< processed without a reply (broadcasts, sub 0x0F)
  uint32_t exceptions = 0;       ///< exception responses sent (sub 0x0D)
  uint32_t responses = 0;        ///< normal responses sent
  uint32_t broadcast_writes = 0; ///< broadcast writes applied
  uint32_t other_address = 0;    ///< good frames for another slave (ignored)
};

/// A response to send, or nothing (size 0).
struct Response {
  uint8_t bytes[kMaxAdu]{};
  size_t size = 0;
};

class Slave {
 public:
  Slave(RegisterBank& bank, const RtuTiming& timing) : bank_(bank), framer_(timing) {}

  /// Receive-side entry points: forward to the framer and handle a completed
  /// frame. True when `resp` holds a response to transmit now (the request's
  /// t3.5 has passed, so the line is free, Serial Line §2.5.1.1).
  bool feed(uint8_t byte, uint32_t t_us, Response& resp);
  bool poll(uint32_t now_us, Response& resp);
  void reset(uint32_t now_us) { framer_.reset(now_us); }

  /// Handle one ADU with a good CRC (address, PDU, CRC). The request parser:
  /// also the fuzz target's entry point. True when `resp` holds a response.
  bool handle(const uint8_t* adu, size_t len, Response& resp);

  const RtuFramer& framer() const { return framer_; }
  const SlaveCounters& counters() const { return counters_; }

 private:
  bool exception(uint8_t addr, uint8_t fc, Exception e, Response& resp);
  bool reply(uint8_t addr, uint8_t fc, const uint8_t* data, size_t n, Response& resp);
  bool diagnostics(uint8_t addr, const uint8_t* pdu, size_t n, Response& resp);
  uint16_t diag_counter(uint16_t sub) const;

  RegisterBank& bank_;
  RtuFramer framer_;
  SlaveCounters counters_{};
};

}  // namespace modbus
