#pragma once
// The human command line of `probe-surface --send 'CMD'` (README.md "Commands"):
// text → comms::Command, checked with the same pure parser the probe runs, so
// a command the probe would refuse is refused here before it is sent; and the
// text that shows an ack or a nack. Host only.
#include <string>

#include "comms/commands.hpp"
#include "comms/messages.hpp"

namespace surface {

struct CommandText {
  bool ok = false;
  comms::Command command{};  ///< valid when ok (seq is set when it is framed)
  std::string error;         ///< one line when !ok
};

/// Parse e.g. "set-md 1234.5", "set-ref 56125 70.1 14.2" (B in nT, or with an
/// "mG" suffix in mgauss), "read-config d_m". Never throws.
CommandText parse_command_text(const std::string& text);

/// Names and argument forms, for --help and errors.
const char* command_text_usage();

/// "seq 123, d_m = 0.6" style: what an ack to `c` says.
std::string describe_ack(const comms::Command& c, const comms::Ack& a);
/// "out-of-range (detail 0)" style: why a nack.
std::string describe_nack(const comms::Nack& n);

}  // namespace surface
