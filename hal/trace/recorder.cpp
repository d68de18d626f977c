#include "hal/trace/recorder.hpp"

#include <algorithm>
#include <cstdint>
#include <ctime>
#include <utility>

namespace hal::trace {

namespace {
void fill_header(TraceHeader& header, hal::Clock& clock) {
  if (header.start_ns == 0) header.start_ns = clock.now_ns();
  if (header.created_unix_s == 0) header.created_unix_s = static_cast<int64_t>(std::time(nullptr));
}
}  // namespace

bool TraceRecorder::open(const std::string& path, TraceHeader header, TraceError& err) {
  fill_header(header, clock_);
  std::lock_guard<std::mutex> lock(mu_);
  return writer_.open_file(path, header, err);
}

bool TraceRecorder::open(std::unique_ptr<ByteSink> sink, TraceHeader header, TraceError& err, const std::string& name) {
  fill_header(header, clock_);
  std::lock_guard<std::mutex> lock(mu_);
  return writer_.open_sink(std::move(sink), header, err, name);
}

bool TraceRecorder::is_open() const {
  std::lock_guard<std::mutex> lock(mu_);
  return writer_.is_open();
}

bool TraceRecorder::close(TraceError& err) {
  std::lock_guard<std::mutex> lock(mu_);
  bool ok = writer_.close(err);
  if (ok && lost_unbuilt_ != 0) {
    err = {TraceError::Kind::kIo, writer_.stats().records_written, 0,
           std::to_string(lost_unbuilt_) + " trace records lost (out of memory)"};
    ok = false;
  }
  return ok;
}

void TraceRecorder::flush() {
  std::lock_guard<std::mutex> lock(mu_);
  writer_.flush();
}

WriteStats TraceRecorder::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  WriteStats s = writer_.stats();
  s.records_dropped += lost_unbuilt_;
  if (lost_unbuilt_ != 0) {
    ++s.write_errors;
    if (s.first_error.empty()) s.first_error = "out of memory";
  }
  return s;
}

void TraceRecorder::record(const TraceRecord& r) noexcept {
  try {
    std::lock_guard<std::mutex> lock(mu_);
    writer_.write(r);
  } catch (...) {
    // Only reachable on allocation failure or a broken mutex; the counter is
    // read without the lock being required for correctness of the bus call.
    ++lost_unbuilt_;
  }
}

void TraceRecorder::record_spi(int64_t t_ns, uint8_t cs, const hal::SpiTransfer& t, size_t first, size_t words,
                               Status status) noexcept {
  try {
    SpiRecord s;
    s.t_ns = t_ns;
    s.cs = cs;
    s.hold_cs = t.hold_cs;
    s.status = status;
    s.clock_hz = t.clock_hz;
    s.stall_us = t.stall_us;
    s.mosi.assign(t.mosi + first, t.mosi + first + words);
    s.miso.assign(t.miso + first, t.miso + first + words);
    record(TraceRecord{std::move(s)});
  } catch (...) {
    ++lost_unbuilt_;
  }
}

Status RecordingSpiDevice::transfer(const hal::SpiTransfer& t) {
  if (t.words == 0 || t.mosi == nullptr || t.miso == nullptr || t.words > kMaxTransferWords) {
    return Status::kInvalidArgument;
  }
  const uint8_t cs = inner_.chip_select();
  if (t.hold_cs) {
    const int64_t t_ns = rec_.clock().now_ns();
    const Status st = inner_.transfer(t);
    rec_.record_spi(t_ns, cs, t, 0, t.words, st);
    return st;
  }
  for (size_t i = 0; i < t.words; ++i) {
    hal::SpiTransfer one = t;
    one.mosi = t.mosi + i;
    one.miso = t.miso + i;
    one.words = 1;
    const int64_t t_ns = rec_.clock().now_ns();
    const Status st = inner_.transfer(one);
    rec_.record_spi(t_ns, cs, one, 0, 1, st);
    if (st != Status::kOk) return st;
  }
  return Status::kOk;
}

Status RecordingDataReady::wait_edge(uint32_t timeout_us, int64_t& edge_ns) {
  DataReadyRecord d;
  d.t_ns = rec_.clock().now_ns();
  d.line = index_;
  d.timeout_us = timeout_us;
  d.status = inner_.wait_edge(timeout_us, edge_ns);
  d.done_ns = rec_.clock().now_ns();
  // edge_ns is unspecified unless kOk; a fixed 0 keeps traces reproducible.
  d.edge_ns = d.status == Status::kOk ? edge_ns : 0;
  rec_.record(TraceRecord{d});
  return d.status;
}

Status RecordingOutputLine::set(bool active) {
  OutputRecord o;
  o.t_ns = rec_.clock().now_ns();
  o.line = index_;
  o.active = active;
  o.status = inner_.set(active);
  rec_.record(TraceRecord{o});
  return o.status;
}

Status RecordingSerialPort::read(uint8_t* data, size_t cap, size_t& got, uint32_t timeout_us) {
  if (cap > kMaxSerialReadBytes) cap = kMaxSerialReadBytes;
  const int64_t t_ns = rec_.clock().now_ns();
  got = 0;
  const Status st = inner_.read(data, cap, got, timeout_us);
  if (got > cap) got = cap;  // a port that claims more than it was given is not believed
  try {
    SerialReadRecord r;
    r.t_ns = t_ns;
    r.port = index_;
    r.status = st;
    r.cap = static_cast<uint32_t>(cap);
    r.timeout_us = timeout_us;
    if (got != 0) r.data.assign(data, data + got);
    rec_.record(TraceRecord{std::move(r)});
  } catch (...) {
    rec_.record_lost();
  }
  return st;
}

Status RecordingNvStorage::read(size_t offset, uint8_t* data, size_t len) {
  if (offset > UINT32_MAX || len > kMaxStorageReadBytes || (len != 0 && data == nullptr)) {
    return Status::kInvalidArgument;
  }
  const int64_t t_ns = rec_.clock().now_ns();
  const Status st = inner_.read(offset, data, len);
  try {
    StorageReadRecord r;
    r.t_ns = t_ns;
    r.status = st;
    r.storage_bytes = static_cast<uint32_t>(std::min<size_t>(inner_.size(), UINT32_MAX));
    r.offset = static_cast<uint32_t>(offset);
    r.len = static_cast<uint32_t>(len);
    if (st == Status::kOk && len != 0) r.data.assign(data, data + len);
    rec_.record(TraceRecord{std::move(r)});
  } catch (...) {
    rec_.record_lost();
  }
  return st;
}

}  // namespace hal::trace
