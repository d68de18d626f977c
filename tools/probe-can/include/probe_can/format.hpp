#pragma once
// probe-can's text formats: candump's default line and cansend's ID#DATA.
#include <optional>
#include <string>

#include "hal/can.hpp"

namespace probe_can {

/// One frame the way `candump IF` prints it (can-utils, default view):
///   "  " IF "  " ID "   [" LEN "]" then "  " and the bytes "11 22 33"
/// ID is 3 uppercase hex digits (11-bit) or 8 (29-bit); an FD frame shows its
/// length as two digits with two spaces before it ("  [12]").
std::string candump_line(const std::string& ifname, const hal::CanFrame& f);

/// Parse cansend's "123#11223344" (11-bit: 3 hex digits; 29-bit: 8), data
/// bytes as hex pairs, '.' allowed between them, at most 8. Remote frames
/// ("123#R") and FD ("123##...") are refused. nullopt with `err` set.
std::optional<hal::CanFrame> parse_cansend(const std::string& text, std::string& err);

}  // namespace probe_can
