// libFuzzer target: probe-surface's typed commands (tools/probe-surface/
// command_text.cpp: `--send 'set-md 1234.5'` and the live prompt).
// Input: byte 0 picks the mode (mod 2), the rest is
//   - 0: the command text, raw;
//   - 1: a recipe: a command name from the list (byte 1) and arguments
//        made of the rest (numbers, key names, words), so the argument
//        checks are reached with real names.
// Bytes after a 0x00 (when there is one) make an Ack and a Nack for the
// describe_* texts.
// Checks, and traps when one breaks:
//  1. a refusal is one line quoting at most ~80 characters of the text;
//  2. an accepted command serialises and the probe's own parser (comms/
//     rs485 parse_command) accepts those bytes as the same command: the
//     surface never sends what the probe would refuse;
//  3. describe_ack and describe_nack give one line of bounded length for any
//     ack or nack.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "command_text.hpp"

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

void one_line(const std::string& s, size_t max) {
  check(!s.empty() && s.find('\n') == std::string::npos && s.find('\r') == std::string::npos && s.size() <= max);
}

const char* const kNames[] = {"ping", "version", "set-md", "set-d", "set-ref", "set-reference", "set-decimation",
                              "set-dec", "start", "stop", "survey", "start-cal", "stop-cal", "read-config",
                              "write-config", "set-mounting", "reset-counters", "SET-MD", "bogus"};
const char* const kWords[] = {"d_m", "decimation", "mag", "acc", "gyro", "rig", "tool", "mG", "561.25mG",
                              "0", "-1", "1e3", "0x10", "nan", "inf", "20000", "20000.01", "1e-45", "70.1"};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const uint8_t* end = static_cast<const uint8_t*>(std::memchr(data + 1, 0, size - 1));
  const size_t text_len = (end ? static_cast<size_t>(end - data) : size) - 1;
  std::string text;
  if (data[0] % 2 == 0) {
    text.assign(reinterpret_cast<const char*>(data + 1), text_len);
  } else {
    text = kNames[data[1] % (sizeof kNames / sizeof kNames[0])];
    for (size_t i = 2; i < 1 + text_len; ++i) {
      text += ' ';
      if (data[i] & 0x80) {
        text += kWords[data[i] % (sizeof kWords / sizeof kWords[0])];
      } else {
        text += std::to_string((static_cast<int>(data[i]) - 64) * 37.5);
      }
    }
  }

  const surface::CommandText r = surface::parse_command_text(text);
  if (!r.ok) {
    one_line(r.error, 1400);  // two quotes of <= 320 (escaped) and the ~400 of the usage
    // At most ~80 characters of the text are quoted: never 100 in a row.
    if (text.size() >= 100) check(r.error.find(text.substr(0, 100)) == std::string::npos);
  } else {
    const comms::CommandPayload p = comms::serialise_command(r.command);
    check(p.ok);
    const comms::ParseResult back =
        comms::parse_command(static_cast<uint8_t>(r.command.id), r.command.seq, p.size ? p.bytes : nullptr, p.size);
    check(back.ok());
    check(back.command == r.command);
    const comms::Ack a{r.command.seq, static_cast<uint8_t>(r.command.id), 0, 0.5f};
    one_line(surface::describe_ack(r.command, a), 200);
  }

  if (end && size - text_len - 2 >= 9) {
    const uint8_t* b = end + 1;
    comms::Ack a;
    a.command_seq = static_cast<uint16_t>(b[0] | (b[1] << 8));
    a.command_id = b[2];
    a.key = b[3];
    std::memcpy(&a.value, b + 4, 4);
    comms::Nack n;
    n.command_seq = a.command_seq;
    n.command_id = b[2];
    n.reason = static_cast<comms::NackReason>(b[8]);
    n.detail = b[3];
    one_line(surface::describe_ack(r.command, a), 200);
    one_line(surface::describe_nack(n), 200);
  }
  return 0;
}
