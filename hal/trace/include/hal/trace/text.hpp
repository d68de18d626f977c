#pragma once
// Text forms of trace records: the `probe-trace dump` line (DESIGN.md §6,
// contract), event lines and the pieces replay reports are built from.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hal/status.hpp"
#include "hal/trace/format.hpp"

namespace hal::trace {

/// Microseconds, rounded toward minus infinity (times before zero stay ordered).
int64_t floor_us(int64_t ns);

/// "3E00,0000,1234": 4-digit uppercase hex, comma separated, bus order. With
/// more than `max_words` words the rest is replaced by "…".
std::string format_words(const std::vector<uint16_t>& words, size_t max_words = SIZE_MAX);

/// Seconds with six decimals, "-0.001500"; exact (integer arithmetic).
std::string format_seconds(int64_t ns);

/// One token, no spaces: "ok", "timeout", "end-of-stream", ...
std::string status_token(Status s);

/// The dump line of one chip-select assertion: "t_us cs mosi miso".
std::string format_dump_line(const SpiRecord& r);

/// `dump --events` line of a data-ready or output record ("# ..."), of an
/// SPI record's non-ok status, of a depth reading ("# t_us depth md_m 12.3456")
/// and of a serial read that returned bytes or failed ("# t_us serial-read
/// port 0 ok bytes 17") and of a storage read ("# t_us storage-read offset
/// 0 len 308 ok crc32 1A2B3C4D", the CRC-32 of the bytes read); empty for an SPI record that succeeded, a depth
/// query without a reading and an empty serial read.
std::string format_event_line(const TraceRecord& r);

}  // namespace hal::trace
