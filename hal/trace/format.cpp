#include "hal/trace/format.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <utility>

#include "mathf/little_endian.hpp"

namespace hal::trace {
namespace {

// Record kinds on the wire. 0 is never used so that a zeroed (e.g. preallocated
// but unwritten) region of a file reads as an error, not as a record.
enum Wire : uint8_t {
  kWireSpi = 1,
  kWireDataReady = 2,
  kWireOutput = 3,
  kWireDepth = 4,       ///< format version 2
  kWireSerialRead = 5,  ///< format version 2
  kWireStorageRead = 6, ///< format version 3
  kWireFooter = 0xFF,
};

constexpr uint32_t kSpiFixedBytes = 8 + 1 + 1 + 1 + 4 + 4 + 4;
constexpr uint32_t kDataReadyBytes = 8 + 8 + 1 + 1 + 4 + 8;
constexpr uint32_t kOutputBytes = 8 + 1 + 1 + 1;
constexpr uint32_t kDepthBytes = 8 + 1 + 8;
constexpr uint32_t kSerialReadFixedBytes = 8 + 1 + 1 + 4 + 4 + 4;
constexpr uint32_t kStorageReadFixedBytes = 8 + 1 + 4 + 4 + 4;
constexpr uint32_t kFooterPayloadBytes = 8 + 4;
constexpr uint32_t kRecordPrefixBytes = 1 + 4;
constexpr uint8_t kSpiFlagHoldCs = 0x01;
constexpr size_t kWriteBlockBytes = 64 * 1024;

// ----- explicit little-endian encoding: the file layout never depends on the
// host's struct layout or byte order.
void put_u8(std::vector<uint8_t>& b, uint8_t v) { b.push_back(v); }
// Appends the field's little-endian bytes (mathf::le's layout).
template <class T, void (*Put)(uint8_t*, T)>
void append(std::vector<uint8_t>& b, T v) {
  uint8_t bytes[sizeof(T)];
  Put(bytes, v);
  b.insert(b.end(), bytes, bytes + sizeof(T));
}
void put_u16(std::vector<uint8_t>& b, uint16_t v) { append<uint16_t, mathf::le::put_u16>(b, v); }
void put_u32(std::vector<uint8_t>& b, uint32_t v) { append<uint32_t, mathf::le::put_u32>(b, v); }
void put_u64(std::vector<uint8_t>& b, uint64_t v) { append<uint64_t, mathf::le::put_u64>(b, v); }
void put_i64(std::vector<uint8_t>& b, int64_t v) { put_u64(b, static_cast<uint64_t>(v)); }

using namespace mathf::le;  // the formats' little-endian fields
int64_t get_i64(const uint8_t* p) { return static_cast<int64_t>(get_u64(p)); }

bool valid_status(uint8_t s) { return s <= static_cast<uint8_t>(Status::kDiverged); }

const char* wire_name(uint8_t kind) {
  switch (kind) {
    case kWireSpi: return "spi";
    case kWireDataReady: return "data-ready";
    case kWireOutput: return "output";
    case kWireDepth: return "depth";
    case kWireSerialRead: return "serial-read";
    case kWireStorageRead: return "storage-read";
    case kWireFooter: return "footer";
    default: return "unknown";
  }
}

void encode_header(std::vector<uint8_t>& b, const TraceHeader& h) {
  b.insert(b.end(), std::begin(kMagic), std::end(kMagic));
  put_u16(b, kFormatVersion);
  put_u16(b, 0);  // reserved
  put_i64(b, h.start_ns);
  put_i64(b, h.created_unix_s);
  // Over-long strings are cut rather than refused: a header must always be
  // writable, and the reader's limits must hold for every file we write.
  const size_t plen = std::min<size_t>(h.producer.size(), kMaxProducerBytes);
  put_u16(b, static_cast<uint16_t>(plen));
  b.insert(b.end(), h.producer.begin(), h.producer.begin() + static_cast<std::ptrdiff_t>(plen));
  const size_t dlen = std::min<size_t>(h.description.size(), kMaxDescriptionBytes);
  put_u32(b, static_cast<uint32_t>(dlen));
  b.insert(b.end(), h.description.begin(), h.description.begin() + static_cast<std::ptrdiff_t>(dlen));
}

void encode_record(std::vector<uint8_t>& b, const TraceRecord& rec) {
  if (const auto* s = std::get_if<SpiRecord>(&rec)) {
    const size_t words = s->mosi.size();  // valid_for_writing() bounded it
    put_u8(b, kWireSpi);
    put_u32(b, kSpiFixedBytes + static_cast<uint32_t>(4 * words));
    put_i64(b, s->t_ns);
    put_u8(b, s->cs);
    put_u8(b, s->hold_cs ? kSpiFlagHoldCs : 0);
    put_u8(b, static_cast<uint8_t>(s->status));
    put_u32(b, s->clock_hz);
    put_u32(b, s->stall_us);
    put_u32(b, static_cast<uint32_t>(words));
    for (size_t i = 0; i < words; ++i) put_u16(b, s->mosi[i]);
    for (size_t i = 0; i < words; ++i) put_u16(b, s->miso[i]);
  } else if (const auto* d = std::get_if<DataReadyRecord>(&rec)) {
    put_u8(b, kWireDataReady);
    put_u32(b, kDataReadyBytes);
    put_i64(b, d->t_ns);
    put_i64(b, d->done_ns);
    put_u8(b, d->line);
    put_u8(b, static_cast<uint8_t>(d->status));
    put_u32(b, d->timeout_us);
    put_i64(b, d->edge_ns);
  } else if (const auto* o = std::get_if<OutputRecord>(&rec)) {
    put_u8(b, kWireOutput);
    put_u32(b, kOutputBytes);
    put_i64(b, o->t_ns);
    put_u8(b, o->line);
    put_u8(b, o->active ? 1 : 0);
    put_u8(b, static_cast<uint8_t>(o->status));
  } else if (const auto* m = std::get_if<DepthRecord>(&rec)) {
    put_u8(b, kWireDepth);
    put_u32(b, kDepthBytes);
    put_i64(b, m->t_ns);
    put_u8(b, m->valid ? 1 : 0);
    uint64_t bits = 0;
    const double md = m->valid ? m->md_m : 0.0;
    std::memcpy(&bits, &md, sizeof bits);  // IEEE 754 binary64, little-endian like every field
    put_u64(b, bits);
  } else if (const auto* r = std::get_if<SerialReadRecord>(&rec)) {
    put_u8(b, kWireSerialRead);
    put_u32(b, kSerialReadFixedBytes + static_cast<uint32_t>(r->data.size()));
    put_i64(b, r->t_ns);
    put_u8(b, r->port);
    put_u8(b, static_cast<uint8_t>(r->status));
    put_u32(b, r->cap);
    put_u32(b, r->timeout_us);
    put_u32(b, static_cast<uint32_t>(r->data.size()));
    b.insert(b.end(), r->data.begin(), r->data.end());
  } else if (const auto* n = std::get_if<StorageReadRecord>(&rec)) {
    put_u8(b, kWireStorageRead);
    put_u32(b, kStorageReadFixedBytes + static_cast<uint32_t>(n->data.size()));
    put_i64(b, n->t_ns);
    put_u8(b, static_cast<uint8_t>(n->status));
    put_u32(b, n->storage_bytes);
    put_u32(b, n->offset);
    put_u32(b, n->len);
    b.insert(b.end(), n->data.begin(), n->data.end());
  }
}

// ----- sinks and sources

class FileSink final : public ByteSink {
 public:
  explicit FileSink(std::FILE* f) : f_(f) {}
  ~FileSink() override {
    if (f_) std::fclose(f_);
  }
  bool write(const uint8_t* data, size_t len, std::string& why) override {
    if (std::fwrite(data, 1, len, f_) == len) return true;
    why = std::strerror(errno);
    return false;
  }
  bool flush(std::string& why) override {
    if (std::fflush(f_) == 0) return true;
    why = std::strerror(errno);
    return false;
  }
  bool close(std::string& why) override {
    std::FILE* f = std::exchange(f_, nullptr);
    if (!f || std::fclose(f) == 0) return true;
    why = std::strerror(errno);
    return false;
  }

 private:
  std::FILE* f_;
};

class MemorySink final : public ByteSink {
 public:
  explicit MemorySink(std::vector<uint8_t>& out) : out_(out) {}
  bool write(const uint8_t* data, size_t len, std::string&) override {
    out_.insert(out_.end(), data, data + len);
    return true;
  }
  bool flush(std::string&) override { return true; }
  bool close(std::string&) override { return true; }

 private:
  std::vector<uint8_t>& out_;
};

// Reads the file in 64 KiB blocks and hands out the small pieces the reader
// asks for (a record is read as 1 + 4 + ~40 bytes) from its own buffer:
// fread's locking and bookkeeping on every piece was ~5 % of a trace
// replay's instructions.
class FileSource final : public ByteSource {
 public:
  explicit FileSource(std::FILE* f) : f_(f), buf_(kBlockBytes) {}
  ~FileSource() override { std::fclose(f_); }
  bool read(uint8_t* data, size_t len, size_t& got, std::string& why) override {
    got = 0;
    while (got < len) {
      if (pos_ == end_) {
        if (eof_) return true;
        pos_ = 0;
        end_ = std::fread(buf_.data(), 1, buf_.size(), f_);
        if (end_ < buf_.size()) {
          if (std::ferror(f_)) {
            why = std::strerror(errno);
            end_ = 0;
            return false;
          }
          eof_ = true;
        }
        if (end_ == 0) return true;
      }
      const size_t n = std::min(len - got, end_ - pos_);
      std::memcpy(data + got, buf_.data() + pos_, n);
      pos_ += n;
      got += n;
    }
    return true;
  }

 private:
  static constexpr size_t kBlockBytes = 64 * 1024;
  std::FILE* f_;
  std::vector<uint8_t> buf_;
  size_t pos_ = 0;
  size_t end_ = 0;
  bool eof_ = false;
};

class MemorySource final : public ByteSource {
 public:
  MemorySource(const uint8_t* bytes, size_t len) : bytes_(bytes), len_(len) {}
  bool read(uint8_t* data, size_t len, size_t& got, std::string&) override {
    got = std::min(len, len_ - pos_);
    if (got) std::memcpy(data, bytes_ + pos_, got);
    pos_ += got;
    return true;
  }

 private:
  const uint8_t* bytes_;
  size_t len_;
  size_t pos_ = 0;
};

// A record the reader would refuse must never reach a file.
bool valid_for_writing(const TraceRecord& rec) {
  if (const auto* r = std::get_if<SerialReadRecord>(&rec)) {
    return r->cap <= kMaxSerialReadBytes && r->data.size() <= r->cap;
  }
  if (const auto* m = std::get_if<DepthRecord>(&rec)) return !m->valid || std::isfinite(m->md_m);
  if (const auto* n = std::get_if<StorageReadRecord>(&rec)) {
    return n->len <= kMaxStorageReadBytes && n->data.size() == (n->status == Status::kOk ? n->len : 0u);
  }
  const auto* s = std::get_if<SpiRecord>(&rec);
  if (!s) return true;
  const size_t n = s->mosi.size();
  return n >= 1 && n <= kMaxTransferWords && s->miso.size() == n && (s->hold_cs || n == 1);
}

}  // namespace

int64_t record_time_ns(const TraceRecord& r) {
  return std::visit([](const auto& x) { return x.t_ns; }, r);
}

// ====================================================================== writer

TraceWriter::~TraceWriter() {
  if (sink_) {
    TraceError ignored;
    close(ignored);
  }
}

bool TraceWriter::open_file(const std::string& path, const TraceHeader& header, TraceError& err) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    err = {TraceError::Kind::kIo, 0, 0, path + ": cannot create trace: " + std::strerror(errno)};
    return false;
  }
  // Our own block buffer decides when bytes reach the disk; stdio buffering on
  // top would report a disk-full error late, against the wrong records.
  std::setvbuf(f, nullptr, _IONBF, 0);
  name_ = path;
  return open_sink(std::make_unique<FileSink>(f), header, err);
}

bool TraceWriter::open_memory(std::vector<uint8_t>& out, const TraceHeader& header, TraceError& err) {
  if (name_.empty()) name_ = "<memory>";
  return open_sink(std::make_unique<MemorySink>(out), header, err);
}

bool TraceWriter::open_sink(std::unique_ptr<ByteSink> sink, const TraceHeader& header, TraceError& err,
                            const std::string& name) {
  if (sink_) {
    TraceError ignored;
    close(ignored);
  }
  if (!name.empty()) name_ = name;
  if (name_.empty()) name_ = "<trace>";
  sink_ = std::move(sink);
  buffer_.clear();
  records_in_buffer_ = 0;
  record_count_ = 0;
  failed_ = false;
  stats_ = {};
  encode_header(buffer_, header);
  crc_ = crc32_update(0, buffer_.data(), buffer_.size());
  // Write the header now: a file that cannot take even the header should
  // fail at open, where the caller can still choose not to record.
  drain();
  if (failed_) {
    err = {TraceError::Kind::kIo, 0, 0, name_ + ": cannot write trace header: " + stats_.first_error};
    std::string why;
    sink_->close(why);
    sink_.reset();
    return false;
  }
  return true;
}

void TraceWriter::write(const TraceRecord& r) {
  if (!sink_ || failed_) {
    ++stats_.records_dropped;
    return;
  }
  if (!valid_for_writing(r)) {
    ++stats_.records_rejected;
    return;
  }
  const size_t before = buffer_.size();
  encode_record(buffer_, r);
  crc_ = crc32_update(crc_, buffer_.data() + before, buffer_.size() - before);
  ++records_in_buffer_;
  ++record_count_;
  if (buffer_.size() >= kWriteBlockBytes) drain();
}

void TraceWriter::flush() {
  if (!sink_ || failed_) return;
  drain();
  std::string why;
  if (!failed_ && !sink_->flush(why)) fail(why);
}

void TraceWriter::fail(const std::string& why) {
  ++stats_.write_errors;
  if (stats_.first_error.empty()) stats_.first_error = why.empty() ? "write failed" : why;
  if (!failed_) {
    // Whatever was in the block may be partly on disk: count it as lost.
    stats_.records_dropped += records_in_buffer_;
    records_in_buffer_ = 0;
  }
  failed_ = true;
  buffer_.clear();
}

void TraceWriter::drain() {
  if (buffer_.empty() || failed_) return;
  std::string why;
  if (!sink_->write(buffer_.data(), buffer_.size(), why)) {
    fail(why);
    return;
  }
  stats_.records_written += records_in_buffer_;
  records_in_buffer_ = 0;
  buffer_.clear();
}

bool TraceWriter::close(TraceError& err) {
  if (!sink_) return stats_.ok();
  if (!failed_) {
    put_u8(buffer_, kWireFooter);
    put_u32(buffer_, kFooterPayloadBytes);
    put_u64(buffer_, record_count_);
    // The CRC covers everything before its own field, the footer's count too.
    const size_t crc_from = buffer_.size() - (kRecordPrefixBytes + 8);
    const uint32_t crc = crc32_update(crc_, buffer_.data() + crc_from, buffer_.size() - crc_from);
    put_u32(buffer_, crc);
    drain();
  }
  std::string why;
  if (!failed_ && !sink_->close(why)) fail(why);
  sink_.reset();
  if (stats_.write_errors != 0) {
    err = {TraceError::Kind::kIo, stats_.records_written, 0,
           name_ + ": trace write failed (" + stats_.first_error + "): " +
               std::to_string(stats_.records_dropped) + " records lost, " +
               std::to_string(stats_.records_written) + " written, file left without footer"};
    return false;
  }
  if (stats_.records_rejected != 0) {
    err = {TraceError::Kind::kBadRecord, stats_.records_written, 0,
           name_ + ": " + std::to_string(stats_.records_rejected) +
               " invalid records were not written (empty, mismatched MOSI/MISO, or several words without hold_cs)"};
    return false;
  }
  return true;
}

// ====================================================================== reader

TraceReader::~TraceReader() = default;

bool TraceReader::open_file(const std::string& path, TraceError& err) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    err = {TraceError::Kind::kIo, 0, 0, path + ": cannot open: " + std::strerror(errno)};
    return false;
  }
  return open_source(std::make_unique<FileSource>(f), path, err);
}

bool TraceReader::open_memory(const uint8_t* bytes, size_t len, TraceError& err, std::string name) {
  return open_source(std::make_unique<MemorySource>(bytes, len), std::move(name), err);
}

void TraceReader::set_error(TraceError& err, TraceError::Kind kind, uint64_t offset, const std::string& what) {
  err.kind = kind;
  err.record_index = records_read_;
  err.byte_offset = offset;
  err.message = name_ + ": " + what;
  sticky_ = err;
}

std::string TraceReader::describe(const ReadWhat& what) const {
  if (what.text != nullptr) return what.text;
  if (what.footer_body) return "footer at byte " + std::to_string(what.start);
  return std::string(wire_name(what.kind)) + " record " + std::to_string(records_read_) + " at byte " +
         std::to_string(what.start);
}

bool TraceReader::read_exact(uint8_t* data, size_t len, TraceError& err, const ReadWhat& what) {
  size_t total = 0;
  while (total < len) {
    size_t got = 0;
    std::string why;
    if (!src_->read(data + total, len - total, got, why)) {
      set_error(err, TraceError::Kind::kIo, offset_ + total, "read error in " + describe(what) + ": " + why);
      return false;
    }
    if (got == 0) break;
    total += got;
  }
  crc_ = crc32_update(crc_, data, total);
  offset_ += total;
  if (total < len) {
    set_error(err, TraceError::Kind::kTruncated, offset_,
              std::string("truncated: file ends at byte ") + std::to_string(offset_) + " inside " + describe(what));
    return false;
  }
  return true;
}

bool TraceReader::open_source(std::unique_ptr<ByteSource> src, std::string name, TraceError& err) {
  src_ = std::move(src);
  name_ = std::move(name);
  header_ = {};
  offset_ = 0;
  records_read_ = 0;
  crc_ = 0;
  footer_crc_ = 0;
  done_ = false;
  sticky_ = {};

  uint8_t fixed[8 + 2 + 2 + 8 + 8 + 2];
  size_t got = 0;
  std::string why;
  // The magic is checked on whatever part of it is there, so that a short
  // non-trace file says "not a trace" rather than "truncated".
  if (!src_->read(fixed, 8, got, why)) {
    set_error(err, TraceError::Kind::kIo, 0, "read error: " + why);
    return false;
  }
  while (got < 8) {
    size_t more = 0;
    if (!src_->read(fixed + got, 8 - got, more, why)) {
      set_error(err, TraceError::Kind::kIo, got, "read error: " + why);
      return false;
    }
    if (more == 0) break;
    got += more;
  }
  crc_ = crc32_update(0, fixed, got);
  offset_ = got;
  if (std::memcmp(fixed, kMagic, got) != 0) {
    size_t at = 0;
    while (at < got && fixed[at] == kMagic[at]) ++at;
    set_error(err, TraceError::Kind::kBadMagic, at, "not a probe SPI trace (bad magic at byte " + std::to_string(at) + ")");
    return false;
  }
  if (got < 8) {
    set_error(err, TraceError::Kind::kTruncated, offset_,
              got == 0 ? std::string("empty file, not a trace")
                       : "truncated: file ends at byte " + std::to_string(offset_) + " inside the magic");
    return false;
  }
  if (!read_exact(fixed + 8, 2, err, {"the header"})) return false;
  header_.version = get_u16(fixed + 8);
  if (header_.version < kMinFormatVersion || header_.version > kFormatVersion) {
    set_error(err, TraceError::Kind::kBadVersion, 8,
              "unsupported trace format version " + std::to_string(header_.version) + " (this reader knows " +
                  std::to_string(kMinFormatVersion) + " to " + std::to_string(kFormatVersion) + ")");
    return false;
  }
  if (!read_exact(fixed + 10, sizeof fixed - 10, err, {"the header"})) return false;
  if (get_u16(fixed + 10) != 0) {
    set_error(err, TraceError::Kind::kBadHeader, 10, "bad header: reserved field is not zero (byte 10)");
    return false;
  }
  header_.start_ns = get_i64(fixed + 12);
  header_.created_unix_s = get_i64(fixed + 20);
  const uint16_t plen = get_u16(fixed + 28);
  if (plen > kMaxProducerBytes) {
    set_error(err, TraceError::Kind::kBadHeader, 28,
              "bad header: producer length " + std::to_string(plen) + " over the limit (byte 28)");
    return false;
  }
  header_.producer.resize(plen);
  if (!read_exact(reinterpret_cast<uint8_t*>(header_.producer.data()), plen, err, {"the header"})) return false;
  uint8_t dl[4];
  if (!read_exact(dl, 4, err, {"the header"})) return false;
  const uint32_t dlen = get_u32(dl);
  if (dlen > kMaxDescriptionBytes) {
    set_error(err, TraceError::Kind::kBadHeader, offset_ - 4,
              "bad header: description length " + std::to_string(dlen) + " over the limit (byte " +
                  std::to_string(offset_ - 4) + ")");
    return false;
  }
  header_.description.resize(dlen);
  if (!read_exact(reinterpret_cast<uint8_t*>(header_.description.data()), dlen, err, {"the header"})) return false;
  return true;
}

TraceReader::Next TraceReader::next(TraceRecord& rec, TraceError& err) {
  if (!src_) {
    err = {TraceError::Kind::kIo, 0, 0, "trace reader not open"};
    return Next::kError;
  }
  if (sticky_.kind != TraceError::Kind::kNone) {
    err = sticky_;
    return Next::kError;
  }
  if (done_) return Next::kEnd;

  const uint64_t start = offset_;
  const auto where = [&] { return "record " + std::to_string(records_read_) + " at byte " + std::to_string(start); };
  uint8_t prefix[kRecordPrefixBytes];
  size_t got = 0;
  std::string why;
  if (!src_->read(prefix, 1, got, why)) {
    set_error(err, TraceError::Kind::kIo, start, "read error at " + where() + ": " + why);
    return Next::kError;
  }
  if (got == 0) {
    set_error(err, TraceError::Kind::kTruncated, start,
              "truncated: no footer, file ends at byte " + std::to_string(start) + " after " +
                  std::to_string(records_read_) + " records");
    return Next::kError;
  }
  crc_ = crc32_update(crc_, prefix, 1);
  offset_ += 1;
  const uint8_t kind = prefix[0];
  const bool v2_kind = kind == kWireDepth || kind == kWireSerialRead;
  const bool v3_kind = kind == kWireStorageRead;
  if (kind != kWireSpi && kind != kWireDataReady && kind != kWireOutput && kind != kWireFooter && !v2_kind &&
      !v3_kind) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02X", kind);
    set_error(err, TraceError::Kind::kBadRecord, start, where() + ": unknown record kind " + hex);
    return Next::kError;
  }
  if (v2_kind && header_.version < 2) {
    set_error(err, TraceError::Kind::kBadRecord, start,
              where() + ": a " + wire_name(kind) + " record in a version " + std::to_string(header_.version) +
                  " file (it came with version 2)");
    return Next::kError;
  }
  if (v3_kind && header_.version < 3) {
    set_error(err, TraceError::Kind::kBadRecord, start,
              where() + ": a " + wire_name(kind) + " record in a version " + std::to_string(header_.version) +
                  " file (it came with version 3)");
    return Next::kError;
  }
  const ReadWhat what{nullptr, kind, start, false};
  if (!read_exact(prefix + 1, 4, err, what)) return Next::kError;
  const uint32_t len = get_u32(prefix + 1);

  bool len_ok = false;
  switch (kind) {
    case kWireSpi:
      len_ok = len >= kSpiFixedBytes + 4 && len <= kSpiFixedBytes + 4 * kMaxTransferWords &&
               (len - kSpiFixedBytes) % 4 == 0;
      break;
    case kWireDataReady: len_ok = len == kDataReadyBytes; break;
    case kWireOutput: len_ok = len == kOutputBytes; break;
    case kWireDepth: len_ok = len == kDepthBytes; break;
    case kWireSerialRead: len_ok = len >= kSerialReadFixedBytes && len - kSerialReadFixedBytes <= kMaxSerialReadBytes; break;
    case kWireStorageRead:
      len_ok = len >= kStorageReadFixedBytes && len - kStorageReadFixedBytes <= kMaxStorageReadBytes;
      break;
    case kWireFooter: len_ok = len == kFooterPayloadBytes; break;
    default: break;
  }
  if (!len_ok) {
    set_error(err, kind == kWireFooter ? TraceError::Kind::kBadFooter : TraceError::Kind::kBadRecord, start,
              describe(what) + ": bad length " + std::to_string(len));
    return Next::kError;
  }

  if (kind == kWireFooter) {
    uint8_t count_bytes[8];
    if (!read_exact(count_bytes, 8, err, {nullptr, kind, start, true})) return Next::kError;
    const uint32_t expect = crc_;
    uint8_t crc_bytes[4];
    if (!read_exact(crc_bytes, 4, err, {nullptr, kind, start, true})) return Next::kError;
    footer_crc_ = get_u32(crc_bytes);
    if (footer_crc_ != expect) {
      char msg[128];
      std::snprintf(msg, sizeof msg, "CRC mismatch: footer says %08X, content gives %08X (footer at byte %llu)",
                    footer_crc_, expect, static_cast<unsigned long long>(start));
      set_error(err, TraceError::Kind::kBadCrc, offset_ - 4, msg);
      return Next::kError;
    }
    const uint64_t count = get_u64(count_bytes);
    if (count != records_read_) {
      set_error(err, TraceError::Kind::kBadFooter, start + kRecordPrefixBytes,
                "footer at byte " + std::to_string(start) + " counts " + std::to_string(count) + " records, file has " +
                    std::to_string(records_read_));
      return Next::kError;
    }
    uint8_t extra = 0;
    got = 0;
    if (src_->read(&extra, 1, got, why) && got != 0) {
      set_error(err, TraceError::Kind::kBadFooter, offset_,
                "unexpected bytes after the footer at byte " + std::to_string(offset_));
      return Next::kError;
    }
    done_ = true;
    return Next::kEnd;
  }

  scratch_.resize(len);
  if (!read_exact(scratch_.data(), len, err, what)) return Next::kError;
  const uint8_t* p = scratch_.data();
  auto bad = [&](const std::string& m) {
    set_error(err, TraceError::Kind::kBadRecord, start, describe(what) + ": " + m);
    return Next::kError;
  };

  if (kind == kWireSpi) {
    // Into the SpiRecord `rec` already holds, if it holds one: its vectors
    // keep their capacity (the replay reads every record into the same one).
    if (!std::holds_alternative<SpiRecord>(rec)) rec = SpiRecord{};
    SpiRecord& s = std::get<SpiRecord>(rec);
    s.t_ns = get_i64(p);
    s.cs = p[8];
    const uint8_t flags = p[9];
    if (flags & ~kSpiFlagHoldCs) return bad("unknown flags " + std::to_string(flags));
    s.hold_cs = (flags & kSpiFlagHoldCs) != 0;
    if (!valid_status(p[10])) return bad("unknown status " + std::to_string(p[10]));
    s.status = static_cast<Status>(p[10]);
    s.clock_hz = get_u32(p + 11);
    s.stall_us = get_u32(p + 15);
    const uint32_t words = get_u32(p + 19);
    if (static_cast<uint64_t>(words) * 4 + kSpiFixedBytes != len) {
      return bad("word count " + std::to_string(words) + " does not match length " + std::to_string(len));
    }
    if (!s.hold_cs && words != 1) return bad("a transfer without hold_cs must hold one word");
    s.mosi.resize(words);
    s.miso.resize(words);
    const uint8_t* w = p + kSpiFixedBytes;
    for (uint32_t i = 0; i < words; ++i) s.mosi[i] = get_u16(w + 2 * i);
    w += 2 * static_cast<size_t>(words);
    for (uint32_t i = 0; i < words; ++i) s.miso[i] = get_u16(w + 2 * i);
  } else if (kind == kWireDataReady) {
    DataReadyRecord d;
    d.t_ns = get_i64(p);
    d.done_ns = get_i64(p + 8);
    d.line = p[16];
    if (!valid_status(p[17])) return bad("unknown status " + std::to_string(p[17]));
    d.status = static_cast<Status>(p[17]);
    d.timeout_us = get_u32(p + 18);
    d.edge_ns = get_i64(p + 22);
    rec = d;
  } else if (kind == kWireDepth) {
    DepthRecord m;
    m.t_ns = get_i64(p);
    if (p[8] > 1) return bad("valid " + std::to_string(p[8]) + " is not 0 or 1");
    m.valid = p[8] != 0;
    const uint64_t bits = get_u64(p + 9);
    std::memcpy(&m.md_m, &bits, sizeof bits);
    if (!std::isfinite(m.md_m) || (!m.valid && m.md_m != 0.0)) return bad("depth is not a finite reading");
    rec = m;
  } else if (kind == kWireSerialRead) {
    // Into the SerialReadRecord `rec` already holds, as for SPI records.
    if (!std::holds_alternative<SerialReadRecord>(rec)) rec = SerialReadRecord{};
    SerialReadRecord& r = std::get<SerialReadRecord>(rec);
    r.t_ns = get_i64(p);
    r.port = p[8];
    if (!valid_status(p[9])) return bad("unknown status " + std::to_string(p[9]));
    r.status = static_cast<Status>(p[9]);
    r.cap = get_u32(p + 10);
    r.timeout_us = get_u32(p + 14);
    const uint32_t n = get_u32(p + 18);
    if (static_cast<uint64_t>(n) + kSerialReadFixedBytes != len) {
      return bad("byte count " + std::to_string(n) + " does not match length " + std::to_string(len));
    }
    if (r.cap > kMaxSerialReadBytes || n > r.cap) {
      return bad(std::to_string(n) + " bytes returned for a read of at most " + std::to_string(r.cap));
    }
    r.data.assign(p + kSerialReadFixedBytes, p + kSerialReadFixedBytes + n);
  } else if (kind == kWireStorageRead) {
    StorageReadRecord r;
    r.t_ns = get_i64(p);
    if (!valid_status(p[8])) return bad("unknown status " + std::to_string(p[8]));
    r.status = static_cast<Status>(p[8]);
    r.storage_bytes = get_u32(p + 9);
    r.offset = get_u32(p + 13);
    r.len = get_u32(p + 17);
    const uint32_t n = len - kStorageReadFixedBytes;
    // A failed read returned nothing; a good one exactly what was asked.
    const uint32_t expect = r.status == Status::kOk ? r.len : 0;
    if (r.len > kMaxStorageReadBytes || n != expect) {
      return bad(std::to_string(n) + " bytes for a read of " + std::to_string(r.len) + " that returned " +
                 hal::to_string(r.status));
    }
    r.data.assign(p + kStorageReadFixedBytes, p + len);
    rec = std::move(r);
  } else {
    OutputRecord o;
    o.t_ns = get_i64(p);
    o.line = p[8];
    if (p[9] > 1) return bad("level " + std::to_string(p[9]) + " is not 0 or 1");
    o.active = p[9] != 0;
    if (!valid_status(p[10])) return bad("unknown status " + std::to_string(p[10]));
    o.status = static_cast<Status>(p[10]);
    rec = o;
  }
  ++records_read_;
  return Next::kRecord;
}

// ====================================================================== whole

LoadResult load_trace(TraceReader& reader, Trace& out, TraceError& err, const LoadOptions& opt) {
  out.header = reader.header();
  out.records.clear();
  TraceRecord rec;
  for (;;) {
    switch (reader.next(rec, err)) {
      case TraceReader::Next::kRecord: out.records.push_back(std::move(rec)); break;
      case TraceReader::Next::kEnd: return LoadResult::kOk;
      case TraceReader::Next::kError:
        if (opt.salvage_truncated && err.kind == TraceError::Kind::kTruncated) {
          err.message += " (salvaged " + std::to_string(out.records.size()) + " records, not CRC-checked)";
          return LoadResult::kSalvaged;
        }
        out.records.clear();
        return LoadResult::kFailed;
    }
  }
}

LoadResult load_trace_file(const std::string& path, Trace& out, TraceError& err, const LoadOptions& opt) {
  TraceReader reader;
  if (!reader.open_file(path, err)) return LoadResult::kFailed;
  return load_trace(reader, out, err, opt);
}

LoadResult load_trace_memory(const std::vector<uint8_t>& bytes, Trace& out, TraceError& err,
                             const LoadOptions& opt) {
  TraceReader reader;
  if (!reader.open_memory(bytes.data(), bytes.size(), err)) return LoadResult::kFailed;
  return load_trace(reader, out, err, opt);
}

std::vector<uint8_t> encode_trace(const Trace& trace) {
  std::vector<uint8_t> out;
  TraceWriter w;
  TraceError err;
  if (!w.open_memory(out, trace.header, err)) return out;
  for (const auto& r : trace.records) w.write(r);
  w.close(err);
  return out;
}

}  // namespace hal::trace
