// libFuzzer target: the SPI trace reader (hal/trace/format.cpp), which reads
// the recorded field traces engineers replay on a laptop.
// Input: byte 0 picks the mode (mod 3), the rest is
//   - 0: a whole trace file, raw (bad magic, headers, records, footers);
//   - 1: the record bytes after a valid header, so random records reach
//     the record checks (the footer and its CRC are what they are);
//   - 2: a recipe for records (kind, chip select, words, status, ...) that
//     encode_trace writes as a valid trace, then one bit flipped or the file
//     cut where the first bytes say (or left whole): long runs of valid SPI
//     records, which random bytes alone rarely give.
// Checks, and traps when one breaks:
//  1. no crash under ASan/UBSan; an error has a kind and a message, and a
//     later call gives the same error again (sticky);
//  2. reading every record into one reused TraceRecord (as the replay bus
//     does: an SpiRecord is filled in place) gives the same records as a
//     fresh TraceRecord per call;
//  3. a trace that reads to its end re-encodes to the same bytes;
//  4. whatever records were read before the first error, written out again
//     (encode_trace) load back as a complete, verified trace with the same
//     records, and that file re-encodes to itself.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "hal/trace/format.hpp"

using namespace hal::trace;

namespace {

void check(bool ok) {
  if (!ok) __builtin_trap();
}

// The footer: kind, length, record count (u64) and CRC (u32).
constexpr size_t kFooterBytes = 1 + 4 + 8 + 4;

const std::vector<uint8_t>& header_bytes() {
  static const std::vector<uint8_t> h = [] {
    Trace t;
    t.header.producer = "fuzz_trace_reader";
    t.header.description = "first_t_s=0";
    std::vector<uint8_t> b = encode_trace(t);
    b.resize(b.size() - kFooterBytes);
    return b;
  }();
  return h;
}

// Mode 2: records from a recipe, one after another.
struct Recipe {
  const uint8_t* p;
  size_t n;
  uint8_t byte() {
    if (n == 0) return 0;
    --n;
    return *p++;
  }
  uint32_t u32() { return byte() | (uint32_t{byte()} << 8) | (uint32_t{byte()} << 16) | (uint32_t{byte()} << 24); }
  hal::Status status() { return static_cast<hal::Status>(byte() % 8); }
};

std::vector<uint8_t> recipe_trace(const uint8_t* data, size_t size) {
  Recipe in{data, size};
  const uint32_t damage_at = in.u32();
  const uint8_t damage = in.byte() % 3;  // 0 none, 1 flip a bit, 2 cut
  Trace t;
  t.header.producer = "fuzz_trace_reader";
  int64_t t_ns = 0;
  while (in.n > 0 && t.records.size() < 2000) {
    t_ns += in.byte();
    switch (in.byte() % 6) {
      case 0: {
        SpiRecord r;
        r.t_ns = t_ns;
        r.cs = in.byte() % 4;
        r.hold_cs = (in.byte() & 1u) != 0;
        r.status = in.status();
        r.clock_hz = in.u32();
        r.stall_us = in.byte();
        const size_t words = r.hold_cs ? 1 + in.byte() % 16 : 1;
        for (size_t i = 0; i < words; ++i) {
          r.mosi.push_back(static_cast<uint16_t>(in.byte() << 8 | in.byte()));
          r.miso.push_back(static_cast<uint16_t>(in.byte() << 8 | in.byte()));
        }
        t.records.emplace_back(std::move(r));
        break;
      }
      case 1: {
        DataReadyRecord r;
        r.t_ns = t_ns;
        r.done_ns = t_ns + in.byte();
        r.line = in.byte() % 4;
        r.status = in.status();
        r.timeout_us = in.u32();
        r.edge_ns = r.status == hal::Status::kOk ? r.done_ns : 0;
        t.records.emplace_back(r);
        break;
      }
      case 2: {
        DepthRecord r;
        r.t_ns = t_ns;
        r.valid = (in.byte() & 1u) != 0;
        r.md_m = r.valid ? static_cast<double>(in.u32()) * 1e-3 : 0.0;
        t.records.emplace_back(r);
        break;
      }
      case 3: {
        // A reused SerialReadRecord keeps its vector: a long read then a
        // short one must not leave stale bytes.
        SerialReadRecord r;
        r.t_ns = t_ns;
        r.port = in.byte() % 2;
        r.status = in.status();
        r.cap = 1 + in.byte() % 64;
        r.timeout_us = in.byte();
        const size_t n = in.byte() % (r.cap + 1);
        for (size_t i = 0; i < n; ++i) r.data.push_back(in.byte());
        t.records.emplace_back(std::move(r));
        break;
      }
      case 5: {
        StorageReadRecord r;
        r.t_ns = t_ns;
        r.status = in.status();
        r.storage_bytes = in.u32();
        r.offset = in.byte();
        r.len = in.byte();
        if (r.status == hal::Status::kOk) {
          for (uint32_t i = 0; i < r.len; ++i) r.data.push_back(in.byte());
        }
        t.records.emplace_back(std::move(r));
        break;
      }
      default: {
        OutputRecord r;
        r.t_ns = t_ns;
        r.line = in.byte() % 4;
        r.active = (in.byte() & 1u) != 0;
        r.status = in.status();
        t.records.emplace_back(r);
        break;
      }
    }
  }
  std::vector<uint8_t> b = encode_trace(t);
  if (!b.empty() && damage == 1) b[(damage_at >> 3) % b.size()] ^= static_cast<uint8_t>(1u << (damage_at & 7u));
  if (!b.empty() && damage == 2) b.resize(damage_at % b.size());
  return b;
}

struct Read {
  std::vector<TraceRecord> records;
  TraceReader::Next last = TraceReader::Next::kError;
  TraceError err;
};

// Reads up to 10 000 records; `reuse` reads them all into one TraceRecord.
Read read_all(const std::vector<uint8_t>& bytes, bool reuse, bool& opened) {
  Read r;
  TraceReader reader;
  opened = reader.open_memory(bytes.data(), bytes.size(), r.err);
  if (!opened) {
    check(r.err.kind != TraceError::Kind::kNone && !r.err.message.empty());
    return r;
  }
  TraceRecord shared;
  for (int i = 0; i < 10000; ++i) {
    TraceRecord fresh;
    TraceRecord& rec = reuse ? shared : fresh;
    r.last = reader.next(rec, r.err);
    if (r.last != TraceReader::Next::kRecord) break;
    r.records.push_back(rec);
  }
  if (r.last == TraceReader::Next::kError) {
    check(r.err.kind != TraceError::Kind::kNone && !r.err.message.empty());
    TraceRecord again;
    TraceError err2;
    check(reader.next(again, err2) == TraceReader::Next::kError);
    check(err2.kind == r.err.kind && err2.message == r.err.message);
  }
  if (r.last == TraceReader::Next::kEnd) check(reader.records_read() == r.records.size());
  return r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  std::vector<uint8_t> bytes;
  switch (data[0] % 3) {
    case 0: bytes.assign(data + 1, data + size); break;
    case 1:
      bytes = header_bytes();
      bytes.insert(bytes.end(), data + 1, data + size);
      break;
    default: bytes = recipe_trace(data + 1, size - 1); break;
  }

  bool opened_fresh = false, opened_reused = false;
  const Read fresh = read_all(bytes, false, opened_fresh);
  const Read reused = read_all(bytes, true, opened_reused);
  check(opened_fresh == opened_reused);
  check(fresh.last == reused.last && fresh.records == reused.records);
  if (!opened_fresh) return 0;

  Trace t;
  {
    TraceReader reader;
    TraceError err;
    check(reader.open_memory(bytes.data(), bytes.size(), err));
    t.header = reader.header();
  }
  t.records = fresh.records;
  const std::vector<uint8_t> again = encode_trace(t);
  if (fresh.last == TraceReader::Next::kEnd) check(again == bytes);

  Trace back;
  TraceError err;
  check(load_trace_memory(again, back, err) == LoadResult::kOk);
  check(back.records == t.records);
  check(encode_trace(back) == again);
  return 0;
}
