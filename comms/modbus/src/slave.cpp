#include "comms/modbus/slave.hpp"

#include <cstring>

#include "comms/modbus/crc.hpp"

namespace modbus {

namespace {
uint16_t be16(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }
void put_be16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v >> 8);
  p[1] = static_cast<uint8_t>(v & 0xFFu);
}
}  // namespace

bool Slave::feed(uint8_t byte, uint32_t t_us, Response& resp) {
  RtuFrame f;
  resp.size = 0;
  if (!framer_.feed(byte, t_us, f)) return false;
  return handle(f.data, f.size, resp);
}

bool Slave::poll(uint32_t now_us, Response& resp) {
  RtuFrame f;
  resp.size = 0;
  if (!framer_.poll(now_us, f)) return false;
  return handle(f.data, f.size, resp);
}

bool Slave::exception(uint8_t addr, uint8_t fc, Exception e, Response& resp) {
  // Application Protocol §7: function code with bit 7 set, one exception code.
  if (addr == kBroadcastAddress) {
    ++counters_.no_response;
    return false;
  }
  resp.bytes[0] = addr;
  resp.bytes[1] = static_cast<uint8_t>(fc | 0x80u);
  resp.bytes[2] = static_cast<uint8_t>(e);
  resp.size = append_crc(resp.bytes, 3);
  ++counters_.exceptions;
  return true;
}

bool Slave::reply(uint8_t addr, uint8_t fc, const uint8_t* data, size_t n, Response& resp) {
  if (addr == kBroadcastAddress) {
    ++counters_.no_response;
    return false;
  }
  if (n + 4 > kMaxAdu) return exception(addr, fc, Exception::kSlaveDeviceFailure, resp);  // cannot happen: sizes are checked
  resp.bytes[0] = addr;
  resp.bytes[1] = fc;
  if (n > 0) std::memcpy(resp.bytes + 2, data, n);
  resp.size = append_crc(resp.bytes, 2 + n);
  ++counters_.responses;
  return true;
}

uint16_t Slave::diag_counter(uint16_t sub) const {
  // §6.8.1: the counters are 16 bits on the wire; ours are 32, sent modulo 2^16.
  const RxCounters& rx = framer_.counters();
  uint32_t v = 0;
  switch (sub) {
    case 0x000B: v = rx.frames_ok; break;              // bus message count
    case 0x000C: v = rx.crc_errors; break;             // bus communication error count
    case 0x000D: v = counters_.exceptions; break;      // exception error count
    case 0x000E: v = counters_.slave_messages; break;  // slave message count
    case 0x000F: v = counters_.no_response; break;     // slave no response count
    case 0x0012: v = rx.overruns; break;               // bus character overrun count
    default: break;
  }
  return static_cast<uint16_t>(v & 0xFFFFu);
}

bool Slave::diagnostics(uint8_t addr, const uint8_t* pdu, size_t n, Response& resp) {
  constexpr uint8_t fc = static_cast<uint8_t>(FunctionCode::kDiagnostics);
  // pdu = fc, sub-function (2), data (n - 3 bytes).
  if (n < 3) return exception(addr, fc, Exception::kIllegalDataValue, resp);
  const uint16_t sub = be16(pdu + 1);
  if (addr == kBroadcastAddress) {
    ++counters_.no_response;  // diagnostics are never broadcast (§6.8): nothing to do
    return false;
  }
  if (sub == 0x0000) return reply(addr, fc, pdu + 1, n - 1, resp);  // Return Query Data: echo
  const bool counter = (sub >= 0x000B && sub <= 0x000F) || sub == 0x0012;
  if (!counter) return exception(addr, fc, Exception::kIllegalFunction, resp);
  if (n != 5 || be16(pdu + 3) != 0) return exception(addr, fc, Exception::kIllegalDataValue, resp);
  uint8_t data[4];
  put_be16(data, sub);
  put_be16(data + 2, diag_counter(sub));
  return reply(addr, fc, data, sizeof data, resp);
}

bool Slave::handle(const uint8_t* adu, size_t len, Response& resp) {
  resp.size = 0;
  if (adu == nullptr || len < kMinAdu || len > kMaxAdu) return false;
  const uint8_t addr = adu[0];
  if (addr != kBroadcastAddress && addr != bank_.slave_address()) {
    ++counters_.other_address;  // Serial Line §2.2: not ours, no reply
    return false;
  }
  ++counters_.slave_messages;
  const uint8_t* pdu = adu + 1;
  const size_t n = len - 3;  // PDU bytes: function code + data, CRC stripped
  const uint8_t fc = pdu[0];

  switch (fc) {
    case static_cast<uint8_t>(FunctionCode::kReadHoldingRegisters):
    case static_cast<uint8_t>(FunctionCode::kReadInputRegisters): {
      if (addr == kBroadcastAddress) {
        ++counters_.no_response;  // a broadcast read has no one to answer
        return false;
      }
      if (n != 5) return exception(addr, fc, Exception::kIllegalDataValue, resp);
      const uint16_t start = be16(pdu + 1), qty = be16(pdu + 3);
      if (qty < 1 || qty > kMaxReadQuantity) return exception(addr, fc, Exception::kIllegalDataValue, resp);
      if (static_cast<uint32_t>(start) + qty > 0x10000u)
        return exception(addr, fc, Exception::kIllegalDataAddress, resp);
      uint16_t regs[kMaxReadQuantity];
      const Exception e = fc == static_cast<uint8_t>(FunctionCode::kReadInputRegisters)
                              ? bank_.read_input(start, qty, regs)
                              : bank_.read_holding(start, qty, regs);
      if (e != Exception::kNone) return exception(addr, fc, e, resp);
      uint8_t data[1 + 2 * kMaxReadQuantity];
      data[0] = static_cast<uint8_t>(2 * qty);
      for (uint16_t i = 0; i < qty; ++i) put_be16(data + 1 + 2 * i, regs[i]);
      return reply(addr, fc, data, 1u + 2u * qty, resp);
    }
    case static_cast<uint8_t>(FunctionCode::kWriteSingleRegister): {
      if (n != 5) return exception(addr, fc, Exception::kIllegalDataValue, resp);
      const uint16_t reg = be16(pdu + 1), value = be16(pdu + 3);
      const Exception e = bank_.write_holding(reg, 1, &value);
      if (e != Exception::kNone) return exception(addr, fc, e, resp);
      if (addr == kBroadcastAddress) ++counters_.broadcast_writes;
      return reply(addr, fc, pdu + 1, 4, resp);  // §6.6: echo of the request
    }
    case static_cast<uint8_t>(FunctionCode::kWriteMultipleRegisters): {
      if (n < 6) return exception(addr, fc, Exception::kIllegalDataValue, resp);
      const uint16_t start = be16(pdu + 1), qty = be16(pdu + 3);
      const uint8_t bytes = pdu[5];
      if (qty < 1 || qty > kMaxWriteQuantity || bytes != 2 * qty || n != 6u + bytes)
        return exception(addr, fc, Exception::kIllegalDataValue, resp);
      if (static_cast<uint32_t>(start) + qty > 0x10000u)
        return exception(addr, fc, Exception::kIllegalDataAddress, resp);
      uint16_t values[kMaxWriteQuantity];
      for (uint16_t i = 0; i < qty; ++i) values[i] = be16(pdu + 6 + 2 * i);
      const Exception e = bank_.write_holding(start, qty, values);
      if (e != Exception::kNone) return exception(addr, fc, e, resp);
      if (addr == kBroadcastAddress) ++counters_.broadcast_writes;
      return reply(addr, fc, pdu + 1, 4, resp);  // §6.12: start and quantity
    }
    case static_cast<uint8_t>(FunctionCode::kDiagnostics): return diagnostics(addr, pdu, n, resp);
    default: return exception(addr, fc, Exception::kIllegalFunction, resp);
  }
}

}  // namespace modbus
