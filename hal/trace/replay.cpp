#include "hal/trace/replay.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <utility>
#include <variant>

#include "hal/trace/text.hpp"

namespace hal::trace {
namespace {

// Enough of a burst to recognise it; the full words are in the struct.
constexpr size_t kMaxWordsShown = 8;

CallDescription describe(const TraceRecord& r) {
  CallDescription c;
  if (const auto* s = std::get_if<SpiRecord>(&r)) {
    c.kind = CallDescription::Kind::kSpi;
    c.index = s->cs;
    c.mosi = s->mosi;
    c.hold_cs = s->hold_cs;
    c.clock_hz = s->clock_hz;
    c.stall_us = s->stall_us;
  } else if (const auto* d = std::get_if<DataReadyRecord>(&r)) {
    c.kind = CallDescription::Kind::kDataReady;
    c.index = d->line;
    c.timeout_us = d->timeout_us;
  } else if (const auto* o = std::get_if<OutputRecord>(&r)) {
    c.kind = CallDescription::Kind::kOutput;
    c.index = o->line;
    c.active = o->active;
  } else if (const auto* m = std::get_if<DepthRecord>(&r)) {
    c.kind = CallDescription::Kind::kDepth;
    c.sample_ns = m->t_ns;
  } else if (const auto* sr = std::get_if<SerialReadRecord>(&r)) {
    c.kind = CallDescription::Kind::kSerialRead;
    c.index = sr->port;
    c.cap = sr->cap;
    c.timeout_us = sr->timeout_us;
  } else {
    const auto& n = std::get<StorageReadRecord>(r);
    c.kind = CallDescription::Kind::kStorageRead;
    c.offset = n.offset;
    c.cap = n.len;
  }
  return c;
}

// `other` is the call it is compared with: fields that agree are left out so
// the report points at the difference.
std::string describe_text(const CallDescription& c, const CallDescription& other) {
  const bool same_kind = c.kind == other.kind;
  std::string s;
  switch (c.kind) {
    case CallDescription::Kind::kNone: return "nothing";
    case CallDescription::Kind::kSpi:
      s = "cs" + std::to_string(unsigned{c.index}) + " mosi " + format_words(c.mosi, kMaxWordsShown);
      if (same_kind && c.hold_cs != other.hold_cs) s += c.hold_cs ? " (burst)" : " (frame)";
      if (same_kind && c.clock_hz != other.clock_hz) s += " at " + std::to_string(c.clock_hz) + " Hz";
      if (same_kind && c.stall_us != other.stall_us) s += " stall " + std::to_string(c.stall_us) + " us";
      return s;
    case CallDescription::Kind::kDataReady:
      s = "data-ready wait line " + std::to_string(unsigned{c.index});
      if (!same_kind || c.timeout_us != other.timeout_us) s += " timeout " + std::to_string(c.timeout_us) + " us";
      return s;
    case CallDescription::Kind::kOutput:
      return "output line " + std::to_string(unsigned{c.index}) + (c.active ? " active" : " inactive");
    case CallDescription::Kind::kDepth:
      return "depth query for the sample at t=" + format_seconds(c.sample_ns) + " s";
    case CallDescription::Kind::kSerialRead:
      s = "serial read port " + std::to_string(unsigned{c.index});
      if (!same_kind || c.cap != other.cap) s += " of " + std::to_string(c.cap) + " bytes";
      if (same_kind && c.timeout_us != other.timeout_us) s += " timeout " + std::to_string(c.timeout_us) + " us";
      return s;
    case CallDescription::Kind::kStorageRead:
      return "storage read of " + std::to_string(c.cap) + " bytes at offset " + std::to_string(c.offset);
  }
  return s;
}

}  // namespace

std::string Divergence::message() const {
  return "replay diverged at record " + std::to_string(record_index) + " (t=" + format_seconds(t_ns) +
         " s): expected " + describe_text(expected, got) + " got " + describe_text(got, expected);
}

ReplayBus::ReplayBus(ReplayOptions options) : options_(options), at_end_(true) {
  for (size_t i = 0; i < 256; ++i) {
    devices_[i].bus = this;
    devices_[i].cs = static_cast<uint8_t>(i);
    data_ready_[i].bus = this;
    data_ready_[i].line = static_cast<uint8_t>(i);
    outputs_[i].bus = this;
    outputs_[i].line = static_cast<uint8_t>(i);
    serials_[i].bus = this;
    serials_[i].port = static_cast<uint8_t>(i);
  }
  storage_.bus = this;
}

bool ReplayBus::open(const std::string& path, TraceError& err) {
  path_ = path;
  bytes_.clear();
  at_end_ = true;
  // Verification pass: replaying records a later CRC check condemns would
  // give a driver bug report about data that was never on the bus.
  TraceReader check;
  if (!check.open_file(path, err) || !verify(check, err)) return false;
  if (!reader_.open_file(path, err)) return false;
  start();
  return true;
}

bool ReplayBus::open_memory(std::vector<uint8_t> bytes, TraceError& err) {
  path_ = "<memory>";
  at_end_ = true;
  bytes_ = std::move(bytes);
  TraceReader check;
  if (!check.open_memory(bytes_.data(), bytes_.size(), err) || !verify(check, err)) return false;
  if (!reader_.open_memory(bytes_.data(), bytes_.size(), err)) return false;
  start();
  return true;
}

namespace {

const char* record_kind(const TraceRecord& r) {
  switch (r.index()) {
    case 0: return "spi";
    case 1: return "data-ready";
    case 2: return "output";
    case 3: return "depth";
    case 4: return "serial-read";
    default: return "storage-read";
  }
}

/// The clock times a record carries, in order (a depth record's time is the
/// sample asked about, not the clock: none).
int clock_times(const TraceRecord& r, int64_t (&t)[2]) {
  if (std::holds_alternative<DepthRecord>(r)) return 0;
  t[0] = record_time_ns(r);
  if (const auto* d = std::get_if<DataReadyRecord>(&r)) {
    t[1] = d->done_ns;
    return 2;
  }
  return 1;
}

}  // namespace

bool ReplayBus::check_time(const TraceRecord& rec, uint64_t index, int64_t& clock_ns, TraceError& err) const {
  int64_t t[2] = {0, 0};
  const int n = clock_times(rec, t);
  for (int i = 0; i < n; ++i) {
    // Steps in double: a damaged time near INT64_MAX must not overflow.
    const double step_s = (static_cast<double>(t[i]) - static_cast<double>(clock_ns)) * 1e-9;
    const char* why = nullptr;
    if (t[i] < clock_ns) why = " before the record before it (record times never go back)";
    else if (t[i] - clock_ns > kMaxRecordGapNs) why = " after the record before it (at most 60 s between records)";
    if (why != nullptr) {
      char step[32];
      std::snprintf(step, sizeof step, "%.6g s", step_s < 0 ? -step_s : step_s);
      err.kind = TraceError::Kind::kBadRecord;
      err.record_index = index;
      err.message = path_ + ": " + record_kind(rec) + " record " + std::to_string(index) + " at t=" +
                    format_seconds(t[i]) + " s is " + step + why;
      return false;
    }
    clock_ns = t[i];
  }
  return true;
}

bool ReplayBus::verify(TraceReader& reader, TraceError& err) {
  depth_records_ = 0;
  serial_reads_.fill(0);
  storage_reads_ = 0;
  storage_bytes_ = 0;
  first_storage_read_.reset();
  salvage_warning_.clear();
  TraceRecord rec;
  TraceReader::Next n;
  int64_t clock_ns = reader.header().start_ns;
  uint64_t index = 0;
  while ((n = reader.next(rec, err)) == TraceReader::Next::kRecord) {
    if (!check_time(rec, index++, clock_ns, err)) return false;
    if (std::holds_alternative<DepthRecord>(rec)) {
      ++depth_records_;
    } else if (const auto* r = std::get_if<SerialReadRecord>(&rec)) {
      ++serial_reads_[r->port];
    } else if (const auto* st = std::get_if<StorageReadRecord>(&rec)) {
      if (storage_reads_++ == 0) {
        first_storage_read_ = *st;
        storage_bytes_ = st->storage_bytes;
      }
    }
  }
  if (n != TraceReader::Next::kEnd) {
    if (!(options_.salvage_truncated && err.kind == TraceError::Kind::kTruncated)) return false;
    salvage_warning_ = err.message + " (replaying the " + std::to_string(reader.records_read()) +
                       " records before it, not CRC-checked)";
  }
  record_count_ = reader.records_read();
  return true;
}

void ReplayBus::start() {
  have_next_ = false;
  at_end_ = false;
  spi_past_end_ = false;
  consumed_ = 0;
  divergence_.reset();
  read_error_.reset();
  clock_.now = reader_.header().start_ns;
}

const TraceRecord* ReplayBus::peek(Status& blocked) {
  if (divergence_) {
    blocked = Status::kDiverged;
    return nullptr;
  }
  if (read_error_) {
    blocked = Status::kIoError;
    return nullptr;
  }
  if (!have_next_ && !at_end_) {
    TraceError err;
    // A salvaged trace ends where the verification pass found the cut.
    const bool cut = !salvage_warning_.empty() && consumed_ >= record_count_;
    switch (cut ? TraceReader::Next::kEnd : reader_.next(next_, err)) {
      case TraceReader::Next::kRecord: have_next_ = true; break;
      case TraceReader::Next::kEnd: at_end_ = true; break;
      case TraceReader::Next::kError:
        read_error_ = err;
        at_end_ = true;
        blocked = Status::kIoError;
        return nullptr;
    }
  }
  if (!have_next_) {
    blocked = Status::kEndOfStream;
    return nullptr;
  }
  return &next_;
}

void ReplayBus::consume() {
  have_next_ = false;
  ++consumed_;
}

Status ReplayBus::diverge(const TraceRecord& expected, CallDescription got) {
  Divergence d;
  d.record_index = consumed_;
  d.t_ns = record_time_ns(expected);
  d.expected = describe(expected);
  d.got = std::move(got);
  divergence_ = std::move(d);
  return Status::kDiverged;
}

Status ReplayBus::spi(uint8_t cs, const hal::SpiTransfer& t) noexcept {
  // Same refusal as RecordingSpiDevice: such a call never reached a recording.
  if (t.words == 0 || t.mosi == nullptr || t.miso == nullptr || t.words > kMaxTransferWords) {
    return Status::kInvalidArgument;
  }
  try {
    if (t.hold_cs) return spi_assertion(cs, t, 0, t.words);
    for (size_t i = 0; i < t.words; ++i) {
      const Status st = spi_assertion(cs, t, i, 1);
      if (st != Status::kOk) return st;
    }
    return Status::kOk;
  } catch (...) {
    // Out of memory building a report: the HAL contract has no exceptions.
    return Status::kIoError;
  }
}

Status ReplayBus::spi_assertion(uint8_t cs, const hal::SpiTransfer& t, size_t first, size_t words) {
  Status blocked = Status::kOk;
  const TraceRecord* rec = peek(blocked);
  if (!rec) {
    if (blocked == Status::kEndOfStream) spi_past_end_ = true;
    return blocked;
  }

  const auto* s = std::get_if<SpiRecord>(rec);
  if (!s || s->cs != cs || s->hold_cs != t.hold_cs || s->mosi.size() != words ||
      !std::equal(s->mosi.begin(), s->mosi.end(), t.mosi + first) ||
      (options_.match_clock_and_stall && (s->clock_hz != t.clock_hz || s->stall_us != t.stall_us))) {
    // The call is described only when it diverged (a replay that follows
    // its trace builds no report).
    CallDescription got;
    got.kind = CallDescription::Kind::kSpi;
    got.index = cs;
    got.mosi.assign(t.mosi + first, t.mosi + first + words);
    got.hold_cs = t.hold_cs;
    got.clock_hz = t.clock_hz;
    got.stall_us = t.stall_us;
    return diverge(*rec, std::move(got));
  }
  clock_.advance_to(s->t_ns);
  std::copy(s->miso.begin(), s->miso.end(), t.miso + first);
  const Status st = s->status;
  consume();
  return st;
}

Status ReplayBus::wait(uint8_t line, uint32_t timeout_us, int64_t& edge_ns) noexcept {
  try {
    Status blocked = Status::kOk;
    const TraceRecord* rec = peek(blocked);
    if (!rec) return blocked;
    const auto* d = std::get_if<DataReadyRecord>(rec);
    if (!d || d->line != line || (options_.match_timeouts && d->timeout_us != timeout_us)) {
      CallDescription got;
      got.kind = CallDescription::Kind::kDataReady;
      got.index = line;
      got.timeout_us = timeout_us;
      return diverge(*rec, std::move(got));
    }
    clock_.advance_to(d->t_ns);
    clock_.advance_to(d->done_ns);
    if (d->status == Status::kOk) edge_ns = d->edge_ns;
    const Status st = d->status;
    consume();
    return st;
  } catch (...) {
    return Status::kIoError;
  }
}

Status ReplayBus::set_line(uint8_t line, bool active) noexcept {
  try {
    Status blocked = Status::kOk;
    const TraceRecord* rec = peek(blocked);
    if (!rec) return blocked;
    const auto* o = std::get_if<OutputRecord>(rec);
    if (!o || o->line != line || o->active != active) {
      CallDescription got;
      got.kind = CallDescription::Kind::kOutput;
      got.index = line;
      got.active = active;
      return diverge(*rec, std::move(got));
    }
    clock_.advance_to(o->t_ns);
    const Status st = o->status;
    consume();
    return st;
  } catch (...) {
    return Status::kIoError;
  }
}

Status ReplayBus::depth(int64_t sample_ns, bool& valid, double& md_m) noexcept {
  try {
    Status blocked = Status::kOk;
    const TraceRecord* rec = peek(blocked);
    if (!rec) return blocked;
    const auto* m = std::get_if<DepthRecord>(rec);
    if (!m || m->t_ns != sample_ns) {
      CallDescription got;
      got.kind = CallDescription::Kind::kDepth;
      got.sample_ns = sample_ns;
      return diverge(*rec, std::move(got));
    }
    valid = m->valid;
    md_m = m->md_m;
    consume();
    return Status::kOk;
  } catch (...) {
    return Status::kIoError;
  }
}

Status ReplayBus::serial_read(uint8_t port, uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) noexcept {
  got = 0;
  if (cap > kMaxSerialReadBytes) cap = kMaxSerialReadBytes;  // as RecordingSerialPort cut it
  try {
    Status blocked = Status::kOk;
    const TraceRecord* rec = peek(blocked);
    if (!rec) return blocked;
    const auto* r = std::get_if<SerialReadRecord>(rec);
    if (!r || r->port != port || r->cap != cap || (options_.match_timeouts && r->timeout_us != timeout_us) ||
        (cap != 0 && data == nullptr)) {
      CallDescription c;
      c.kind = CallDescription::Kind::kSerialRead;
      c.index = port;
      c.cap = static_cast<uint32_t>(std::min<size_t>(cap, UINT32_MAX));
      c.timeout_us = timeout_us;
      return diverge(*rec, std::move(c));
    }
    clock_.advance_to(r->t_ns);
    std::copy(r->data.begin(), r->data.end(), data);  // data.size() <= cap, the reader checked
    got = r->data.size();
    const Status st = r->status;
    consume();
    return st;
  } catch (...) {
    return Status::kIoError;
  }
}

Status ReplayBus::storage_read(size_t offset, uint8_t* data, size_t len) noexcept {
  // Same refusal as RecordingNvStorage: such a call never reached a recording.
  if (offset > UINT32_MAX || len > kMaxStorageReadBytes || (len != 0 && data == nullptr)) {
    return Status::kInvalidArgument;
  }
  try {
    Status blocked = Status::kOk;
    const TraceRecord* rec = peek(blocked);
    if (!rec) return blocked;
    const auto* n = std::get_if<StorageReadRecord>(rec);
    if (!n || n->offset != offset || n->len != len) {
      CallDescription c;
      c.kind = CallDescription::Kind::kStorageRead;
      c.offset = offset;
      c.cap = static_cast<uint32_t>(len);
      return diverge(*rec, std::move(c));
    }
    clock_.advance_to(n->t_ns);
    std::copy(n->data.begin(), n->data.end(), data);  // len bytes when ok, none otherwise (the reader checked)
    const Status st = n->status;
    consume();
    return st;
  } catch (...) {
    return Status::kIoError;
  }
}

}  // namespace hal::trace
