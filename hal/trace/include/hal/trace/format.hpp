#pragma once
// SPI trace file: the records, and a streaming writer and reader for the
// versioned binary format described in hal/trace/README.md. Host-only.
// Nothing here throws to the caller: failures come back as TraceError.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "hal/status.hpp"

namespace hal::trace {

inline constexpr uint8_t kMagic[8] = {'P', 'R', 'O', 'B', 'E', 'T', 'R', 'C'};
/// Version 2 added the depth and serial-read records, version 3 the storage
/// read (older files are read as they were written; the writer always
/// writes version 3).
inline constexpr uint16_t kFormatVersion = 3;
inline constexpr uint16_t kMinFormatVersion = 1;

// Limits that keep a corrupt length field from asking for gigabytes. A real
// description is a command line; a real transfer is a burst of a few words.
inline constexpr uint32_t kMaxDescriptionBytes = 1u << 20;
inline constexpr uint32_t kMaxProducerBytes = 1u << 10;
inline constexpr uint32_t kMaxTransferWords = 1u << 16;
/// A serial read asks for a small buffer (the link reads 64 bytes at most).
inline constexpr uint32_t kMaxSerialReadBytes = 1u << 16;
/// A storage read asks for one blob (the calibration is 308 bytes).
inline constexpr uint32_t kMaxStorageReadBytes = 1u << 16;

struct TraceHeader {
  uint16_t version = kFormatVersion;
  int64_t start_ns = 0;         ///< hal::Clock reading when recording started
  int64_t created_unix_s = 0;   ///< wall-clock creation time (UTC), 0 if unknown
  std::string producer;         ///< program and version, e.g. "probe-fw 0.1.0"
  std::string description;      ///< free-form, e.g. the command line
};

/// One chip-select assertion. Without hold_cs a record holds exactly one word.
struct SpiRecord {
  int64_t t_ns = 0;             ///< when the assertion started
  uint8_t cs = 0;
  bool hold_cs = false;
  Status status = Status::kOk;  ///< what the device returned
  uint32_t clock_hz = 0;
  uint32_t stall_us = 0;
  std::vector<uint16_t> mosi;
  std::vector<uint16_t> miso;   ///< same length as mosi
  bool operator==(const SpiRecord&) const = default;
};

/// One DataReadyInput::wait_edge call and its outcome.
struct DataReadyRecord {
  int64_t t_ns = 0;             ///< when the wait started
  int64_t done_ns = 0;          ///< when it returned
  uint8_t line = 0;
  Status status = Status::kOk;  ///< kOk (edge), kTimeout, kEndOfStream, ...
  uint32_t timeout_us = 0;      ///< the timeout the caller asked for
  int64_t edge_ns = 0;          ///< the edge's timestamp; 0 unless status is kOk
  bool operator==(const DataReadyRecord&) const = default;
};

/// One OutputLine::set call (every call, also one that repeats the level).
struct OutputRecord {
  int64_t t_ns = 0;
  uint8_t line = 0;
  bool active = false;
  Status status = Status::kOk;
  bool operator==(const OutputRecord&) const = default;
};

/// One measured-depth query of the loop (firmware::DepthInput::md_at) and
/// its answer (format version 2). Depth is not on the SPI bus: on a probe it
/// is the surface's, on the simulated board the sample CSV's md_m column; a
/// replay needs it for the DAD-KF and the survey stations to follow the run.
struct DepthRecord {
  int64_t t_ns = 0;    ///< the sample time asked about (the tick's data-ready edge)
  bool valid = false;  ///< a reading was there
  double md_m = 0.0;   ///< the reading, m (0 unless valid)
  bool operator==(const DepthRecord&) const = default;
};

/// One SerialPort::read call and what it returned (format version 2): the
/// surface link's input (commands such as set-md), so a replay applies the
/// same commands on the same ticks. Writes are not recorded: they are the
/// firmware's output, which the replay produces again.
struct SerialReadRecord {
  int64_t t_ns = 0;      ///< when the read started
  uint8_t port = 0;      ///< 0 = the RS485/TTL surface link
  Status status = Status::kOk;
  uint32_t cap = 0;      ///< the caller's buffer size (bytes asked for at most)
  uint32_t timeout_us = 0;
  std::vector<uint8_t> data;  ///< the bytes returned (at most cap)
  bool operator==(const SerialReadRecord&) const = default;
};

/// One NvStorage::read call and what it returned (format version 3): the
/// calibration blob the loop loads from the probe's storage before bring-up.
/// It is not on the SPI bus; without it a replay would need to be told which
/// calibration the live run had.
struct StorageReadRecord {
  int64_t t_ns = 0;             ///< when the read started
  Status status = Status::kOk;
  uint32_t storage_bytes = 0;   ///< the storage's size() at the read (the loop checks it first)
  uint32_t offset = 0;          ///< byte offset read from
  uint32_t len = 0;             ///< bytes asked for (≤ kMaxStorageReadBytes)
  std::vector<uint8_t> data;    ///< the bytes read: `len` of them when status is kOk, else none
  bool operator==(const StorageReadRecord&) const = default;
};

using TraceRecord =
    std::variant<SpiRecord, DataReadyRecord, OutputRecord, DepthRecord, SerialReadRecord, StorageReadRecord>;

/// Time of a record (its start) for ordering and reports.
int64_t record_time_ns(const TraceRecord& r);

struct TraceError {
  enum class Kind : uint8_t {
    kNone,
    kIo,          ///< open/read/write failed
    kBadMagic,
    kBadVersion,
    kBadHeader,   ///< header fields out of range
    kTruncated,   ///< the file ends inside the header, a record or before the footer
    kBadRecord,   ///< unknown kind, wrong length, invalid field
    kBadCrc,
    kBadFooter,   ///< record count differs, or bytes after the footer
  };
  Kind kind = Kind::kNone;
  uint64_t record_index = 0;   ///< records successfully read before the problem
  uint64_t byte_offset = 0;    ///< where in the file the problem is
  std::string message;         ///< one line, names the file, record and offset
};

// ---------------------------------------------------------------- writing

/// Where the writer's bytes go. write() returns false on failure (disk full);
/// errno-style detail goes into `why`.
class ByteSink {
 public:
  virtual ~ByteSink() = default;
  virtual bool write(const uint8_t* data, size_t len, std::string& why) = 0;
  virtual bool flush(std::string& why) = 0;
  virtual bool close(std::string& why) = 0;
};

/// What a writer could not write. Never reset: a report of the whole run.
struct WriteStats {
  uint64_t records_written = 0;   ///< records handed to the sink successfully
  uint64_t records_dropped = 0;   ///< records lost to write errors
  uint64_t write_errors = 0;      ///< failed sink calls
  uint64_t records_rejected = 0;  ///< invalid records (a caller bug), not written
  std::string first_error;        ///< empty when there was none
  bool ok() const { return write_errors == 0 && records_rejected == 0; }
};

/// Streaming writer. Records are buffered and handed to the sink in blocks.
/// After the first sink failure nothing more is written (the file would be
/// inconsistent from there): later records are counted as dropped and close()
/// leaves the file without a footer, so a reader sees a truncated file whose
/// records up to the failure can still be salvaged.
class TraceWriter {
 public:
  TraceWriter() = default;
  ~TraceWriter();
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;

  /// Create (truncate) `path` and write the header.
  bool open_file(const std::string& path, const TraceHeader& header, TraceError& err);
  /// Write into `out` (tests, in-memory traces). `out` must outlive the writer.
  bool open_memory(std::vector<uint8_t>& out, const TraceHeader& header, TraceError& err);
  /// Write to any sink (takes ownership); `name` is what errors call it.
  bool open_sink(std::unique_ptr<ByteSink> sink, const TraceHeader& header, TraceError& err,
                 const std::string& name = {});

  bool is_open() const { return sink_ != nullptr; }
  void write(const TraceRecord& r);
  /// Push buffered records to the sink (a crash then loses nothing before here).
  void flush();
  /// Write the footer (unless a write failed) and close. False if any write
  /// failed at any point; `err` then says how many records were lost.
  bool close(TraceError& err);

  const WriteStats& stats() const { return stats_; }

 private:
  void fail(const std::string& why);
  void drain();

  std::unique_ptr<ByteSink> sink_;
  std::string name_;
  std::vector<uint8_t> buffer_;
  uint64_t records_in_buffer_ = 0;
  uint64_t record_count_ = 0;
  uint32_t crc_ = 0;
  bool failed_ = false;
  WriteStats stats_;
};

// ---------------------------------------------------------------- reading

class ByteSource {
 public:
  virtual ~ByteSource() = default;
  /// Read up to `len` bytes; returns how many (0 at end). False on I/O error.
  virtual bool read(uint8_t* data, size_t len, size_t& got, std::string& why) = 0;
};

/// Streaming reader: constant memory however long the trace. The CRC and the
/// record count are checked when the footer is reached, so a caller that must
/// not act on unverified records reads the file through once first (verify()).
class TraceReader {
 public:
  enum class Next : uint8_t { kRecord, kEnd, kError };

  TraceReader() = default;
  ~TraceReader();
  TraceReader(const TraceReader&) = delete;
  TraceReader& operator=(const TraceReader&) = delete;

  /// Open and read the header.
  bool open_file(const std::string& path, TraceError& err);
  /// Read from memory; `bytes` must outlive the reader.
  bool open_memory(const uint8_t* bytes, size_t len, TraceError& err, std::string name = "<memory>");

  const TraceHeader& header() const { return header_; }
  /// kRecord: `rec` holds the next record. kEnd: the footer was read and the
  /// CRC and record count check out. kError: `err` says what and where; every
  /// later call returns kError again, and `rec` may hold a part of the bad
  /// record. An SpiRecord already in `rec` is filled in place (its vectors
  /// keep their capacity).
  Next next(TraceRecord& rec, TraceError& err);
  uint64_t records_read() const { return records_read_; }
  uint32_t crc() const { return footer_crc_; }

 private:
  bool open_source(std::unique_ptr<ByteSource> src, std::string name, TraceError& err);
  /// What a read is for, put into words only when it fails (the text of a
  /// record's context cost two string builds per record on every replay).
  struct ReadWhat {
    const char* text = nullptr;  ///< fixed text ("the header"), or null: the record below
    uint8_t kind = 0;            ///< wire kind of the record
    uint64_t start = 0;          ///< byte offset where the record starts
    bool footer_body = false;    ///< "footer at byte S" instead of "KIND record N at byte S"
  };
  std::string describe(const ReadWhat& what) const;
  bool read_exact(uint8_t* data, size_t len, TraceError& err, const ReadWhat& what);
  void set_error(TraceError& err, TraceError::Kind kind, uint64_t offset, const std::string& what);

  std::unique_ptr<ByteSource> src_;
  std::string name_;
  TraceHeader header_;
  uint64_t offset_ = 0;
  uint64_t records_read_ = 0;
  uint32_t crc_ = 0;
  uint32_t footer_crc_ = 0;
  bool done_ = false;
  TraceError sticky_;
  std::vector<uint8_t> scratch_;
};

/// A whole trace in memory (small traces, tests, tools that need two passes).
struct Trace {
  TraceHeader header;
  std::vector<TraceRecord> records;
};

enum class LoadResult : uint8_t {
  kOk,        ///< complete, CRC and record count verified
  kSalvaged,  ///< truncated; `records` holds the records before the truncation,
              ///< which no checksum has verified (err says where it stopped)
  kFailed,    ///< `err` says why; `records` is empty
};

struct LoadOptions {
  /// Keep the records before a truncation (a field trace whose recorder died)
  /// instead of failing. Only truncation is salvaged: a corrupt record, bad
  /// CRC, magic or version still fails.
  bool salvage_truncated = false;
};

LoadResult load_trace(TraceReader& reader, Trace& out, TraceError& err, const LoadOptions& opt = {});
LoadResult load_trace_file(const std::string& path, Trace& out, TraceError& err, const LoadOptions& opt = {});
LoadResult load_trace_memory(const std::vector<uint8_t>& bytes, Trace& out, TraceError& err,
                             const LoadOptions& opt = {});

/// Write a whole trace to memory (tests, tools).
std::vector<uint8_t> encode_trace(const Trace& trace);

/// CRC-32 (IEEE 802.3, reflected, as zlib). `crc` is the running value
/// (start with 0).
uint32_t crc32_update(uint32_t crc, const uint8_t* data, size_t len);

}  // namespace hal::trace
