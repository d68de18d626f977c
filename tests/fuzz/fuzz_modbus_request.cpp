// libFuzzer target: the Modbus RTU request parser and framer (comms/modbus).
// Input: byte 0 selects the slave address the bank answers to (1..247),
// the rest is split in two halves:
//   1. handed to Slave::handle as one ADU (the request parser after a good
//      CRC; the CRC is recomputed so the parser, not the CRC, is exercised);
//   2. fed to the framer as a byte stream, each byte preceded by a time step
//      taken from the input (so gaps, t1.5/t3.5 boundaries, wrap-around and
//      overruns are all reached).
// Checks, and traps when one breaks:
//  - a response is a well-formed ADU: ≤ 256 bytes, our address, a valid CRC,
//    the request's function code (bit 7 set on exceptions, with code 1..3);
//  - a read response's byte count matches the quantity asked for;
//  - broadcasts and other addresses are never answered;
//  - a holding register never holds a value outside its documented range;
//  - an exception response leaves every holding register unchanged;
//  - framer counters only grow, and frames_ok never exceeds the frames
//    that could have been delimited.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "comms/modbus/crc.hpp"
#include "comms/modbus/probe_registers.hpp"
#include "comms/modbus/slave.hpp"

using namespace modbus;

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

void check_holding_in_range(const ProbeRegisters& regs) {
  for (uint16_t a = 0; a < holding::kCount; ++a) {
    const HoldingSpec* s = holding_spec(a);
    check(s != nullptr);
    const uint16_t raw = regs.holding(a);
    const int32_t v = s->is_signed ? static_cast<int16_t>(raw) : raw;
    check(v >= s->min && v <= s->max);
  }
}

void check_response(const uint8_t* req, size_t req_len, const Response& r, uint8_t our_addr) {
  check(r.size >= 5 && r.size <= kMaxAdu);
  check(crc_ok(r.bytes, r.size));
  check(req[0] == our_addr && r.bytes[0] == our_addr);
  check((r.bytes[1] & 0x7F) == (req[1] & 0x7F));
  if ((r.bytes[1] & 0x80) != 0 && r.size == 5) {
    check(r.bytes[2] >= 1 && r.bytes[2] <= 3);
    return;
  }
  check(req[1] < 0x80);
  if (req[1] == 0x03 || req[1] == 0x04) {
    check(req_len == 8);
    const uint16_t qty = static_cast<uint16_t>((req[4] << 8) | req[5]);
    check(r.bytes[2] == 2 * qty && r.size == 5u + 2u * qty);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  ProbeRegisters regs;
  const uint8_t addr = static_cast<uint8_t>(1 + data[0] % 247);
  check(regs.set_slave_address(addr));
  Slave slave(regs, rtu_timing(19200));
  const uint8_t* body = data + 1;
  const size_t n = size - 1;
  const size_t half = n / 2;

  // 1. The request parser on one ADU with a good CRC.
  if (half >= 2 && half + 2 <= kMaxAdu) {
    uint8_t adu[kMaxAdu];
    std::memcpy(adu, body, half);
    const size_t len = append_crc(adu, half);
    uint16_t before[holding::kCount];
    for (uint16_t a = 0; a < holding::kCount; ++a) before[a] = regs.holding(a);
    Response r;
    const bool sent = slave.handle(adu, len, r);
    check(sent == (r.size > 0));
    if (adu[0] != addr) check(!sent);
    if (sent) {
      check_response(adu, len, r, addr);
      if ((r.bytes[1] & 0x80) != 0) {
        for (uint16_t a = 0; a < holding::kCount; ++a) check(regs.holding(a) == before[a]);
      }
    }
    check_holding_in_range(regs);
  }

  // 2. The framer and slave on a timed byte stream: pairs (time step, byte).
  const uint8_t* s = body + half;
  const size_t m = n - half;
  uint32_t t = 0xFFFF'0000u;  // close to the wrap of the µs counter
  slave.reset(t);
  RxCounters last = slave.framer().counters();
  uint32_t bytes_fed = 0;
  for (size_t i = 0; i + 1 < m; i += 2) {
    // Steps up to ~5.4 ms in a non-linear spread: most small, some beyond t3.5.
    const uint32_t step = static_cast<uint32_t>(s[i]) * static_cast<uint32_t>(s[i]) / 12u;
    t += step;
    Response r;
    if (slave.feed(s[i + 1], t, r)) check(r.size >= 5 && crc_ok(r.bytes, r.size) && r.bytes[0] == addr);
    ++bytes_fed;
    if ((s[i] & 0x0F) == 0x0F) {
      if (slave.poll(t + 2100, r)) check(r.size >= 5 && crc_ok(r.bytes, r.size) && r.bytes[0] == addr);
    }
    const RxCounters& c = slave.framer().counters();
    check(c.frames_ok >= last.frames_ok && c.crc_errors >= last.crc_errors && c.bad_frames >= last.bad_frames);
    check(c.bad_frames == c.gap_errors + c.overruns + c.too_short);
    last = c;
  }
  Response r;
  slave.poll(t + 1'000'000, r);
  const RxCounters& c = slave.framer().counters();
  // Every delimited frame has ≥ 4 bytes, so at most bytes/4 good frames.
  check(c.frames_ok <= bytes_fed / kMinAdu);
  check_holding_in_range(regs);
  return 0;
}
