#pragma once
// Sample pack: the sample CSV (DESIGN.md §5) in a compact binary form that the
// Cortex-M4 image can stream (it cannot parse CSV: newlib's strtod allocates),
// and the SampleSource that feeds it to the simulated chips with exactly the
// rule fw_host::CsvSampleSource applies to the CSV, so that the M4 image and
// `probe-fw --hal sim --samples S.csv` see bit-identical physics. The byte
// layout and the reader's checks: hal/sim/README.md "Sample pack".
//
// Probe path: no heap, no exceptions; float maths except the double time
// comparisons that must match CsvSampleSource bit for bit.
#include <cstddef>
#include <cstdint>

#include "hal/sim/sample.hpp"

namespace hal::sim {

/// Where the pack's bytes come from: semihosting file reads on the M4, a
/// FILE* on the host (probe::FileByteReader), memory in tests.
class ByteReader {
 protected:
  // Not owned through this interface (no deleting destructor on the MCU).
  ~ByteReader() = default;

 public:
  /// Copy up to `n` bytes into `buf` and return how many were copied. A
  /// short count is allowed (the caller asks again for the rest); 0 means
  /// the end of the data or a read error.
  virtual size_t read(uint8_t* buf, size_t n) = 0;
};

inline constexpr uint16_t kPackVersion = 1;
inline constexpr size_t kPackHeaderBytes = 36;
inline constexpr uint8_t kPackUnitA = 0x01;    ///< header `units` bits
inline constexpr uint8_t kPackUnitB = 0x02;
inline constexpr uint8_t kPackHasMd = 0x01;    ///< header `flags` bit
inline constexpr uint8_t kPackRowMd = 0x01;    ///< row `flags` bits
inline constexpr uint8_t kPackRowUnitA = 0x02;
inline constexpr uint8_t kPackRowUnitB = 0x04;
inline constexpr size_t kPackUnitBytes = 40;   ///< 10 floats
/// Bytes of one row for a header `units` mask: 17 + 40 per unit + 4 (CRC).
constexpr size_t pack_row_bytes(uint8_t units) {
  return 17 + kPackUnitBytes * (((units & kPackUnitA) != 0 ? 1u : 0u) + ((units & kPackUnitB) != 0 ? 1u : 0u)) + 4;
}
inline constexpr size_t kPackMaxRowBytes = pack_row_bytes(kPackUnitA | kPackUnitB);  // 101

/// Why a pack stopped. kOk: rows remain; kEnd: every row read and checked.
/// Everything else is an error: the stream ends at the last good row.
enum class PackStatus : uint8_t {
  kOk,
  kEnd,
  kTruncated,     ///< the data ends inside the header or a row, or before the header's row count
  kBadMagic,      ///< not a sample pack
  kBadVersion,    ///< a version this reader does not know
  kHeaderCrc,     ///< header CRC-32 mismatch
  kBadHeader,     ///< CRC fine but fields inconsistent (sizes, unknown bits, times, a unit/md no row has)
  kNoRows,        ///< the header says 0 rows
  kRowCrc,        ///< a row's CRC-32 mismatch (corrupt, or rows out of order)
  kBadRow,        ///< CRC fine but the row is invalid (unknown bits, NaN, time not increasing, times ≠ header)
  kTrailingData,  ///< bytes after the last row
};
/// One lowercase phrase, e.g. "row CRC-32 mismatch".
const char* to_string(PackStatus s);
constexpr bool pack_failed(PackStatus s) { return s != PackStatus::kOk && s != PackStatus::kEnd; }

struct PackHeader {
  uint16_t version = kPackVersion;
  uint16_t row_bytes = 0;
  uint8_t units = 0;
  uint8_t flags = 0;
  uint32_t rows = 0;
  double t_first_s = 0.0;
  double t_last_s = 0.0;
  bool has_unit(int unit) const { return unit >= 0 && unit < 2 && (units & (1u << unit)) != 0; }
  bool has_md() const { return (flags & kPackHasMd) != 0; }
};

/// One unit's values in a row, already cast to float.
struct PackUnit {
  float gyro_dps[3] = {0.0f, 0.0f, 0.0f};
  float accel_g[3] = {0.0f, 0.0f, 0.0f};
  float mag_mgauss[3] = {0.0f, 0.0f, 0.0f};
  float temp_c = 0.0f;
};

struct PackRow {
  double t_s = 0.0;
  double md_m = 0.0;    ///< valid when has_md()
  uint8_t flags = 0;    ///< kPackRow* bits
  PackUnit unit[2];
  bool has_unit(int u) const { return u >= 0 && u < 2 && (flags & (kPackRowUnitA << u)) != 0; }
  bool has_md() const { return (flags & kPackRowMd) != 0; }
};

/// CRC-32 (IEEE 802.3, zlib's crc32): pack_crc32(0, "123456789", 9) = 0xCBF43926.
uint32_t pack_crc32(uint32_t crc, const uint8_t* data, size_t len);

/// Encoding and decoding, shared by the host packer and the reader.
/// `encode_pack_header` sets row_bytes from `units` and writes the CRC.
void encode_pack_header(const PackHeader& h, uint8_t (&out)[kPackHeaderBytes]);
/// Magic, version, CRC and field checks; rows == 0 gives kNoRows (with `h` filled).
PackStatus decode_pack_header(const uint8_t (&in)[kPackHeaderBytes], PackHeader& h);
/// Writes pack_row_bytes(units) bytes into `out` (its size `cap` must be at
/// least that) and returns the count, or 0 if it does not fit. Units not in
/// `units` are dropped from the row (their flag bits too).
size_t encode_pack_row(const PackRow& r, uint32_t index, uint8_t units, uint8_t* out, size_t cap);
/// CRC, flag bits against the header, finite time and md, no NaN value.
/// (Time order and the header's first/last times are PackReader's checks.)
PackStatus decode_pack_row(const uint8_t* in, uint32_t index, const PackHeader& h, PackRow& r);

/// Reads a pack row by row, checking everything (header, each row's CRC,
/// increasing times, the header's times and counts, nothing after the end).
/// The first error sticks: no row is delivered after it.
class PackReader {
 public:
  explicit PackReader(ByteReader& in) : in_(in) {}
  PackReader(const PackReader&) = delete;
  PackReader& operator=(const PackReader&) = delete;

  /// Read and check the header (once; later calls return the status).
  PackStatus open();
  /// kOk with the next row in `row`; kEnd after the last one; or the error.
  PackStatus next(PackRow& row);

  /// kOk (rows remain or not opened yet), kEnd, or the error.
  PackStatus status() const { return status_; }
  const PackHeader& header() const { return header_; }
  bool opened() const { return opened_; }
  /// Rows delivered (all checked).
  uint32_t rows_read() const { return rows_read_; }
  /// Errors met: 0, or 1 (the first ends the stream).
  uint32_t errors() const { return pack_failed(status_) ? 1u : 0u; }
  /// For row errors and kTruncated inside the rows: the index of the row
  /// concerned (== rows_read()). Header errors: 0, and error_in_header() true.
  uint32_t error_row() const { return rows_read_; }
  bool error_in_header() const { return pack_failed(status_) && !header_ok_; }
  /// Bytes of the row (or header) a kTruncated error got before the data ended.
  size_t truncated_got() const { return truncated_got_; }

 private:
  PackStatus fail(PackStatus s) { return status_ = s; }
  size_t read_full(uint8_t* buf, size_t n);

  ByteReader& in_;
  PackHeader header_{};
  PackStatus status_ = PackStatus::kOk;
  bool opened_ = false;
  bool header_ok_ = false;
  uint32_t rows_read_ = 0;
  double prev_t_s_ = 0.0;
  uint8_t seen_units_ = 0;   ///< units present in some row so far
  bool seen_md_ = false;
  size_t truncated_got_ = 0;
  uint8_t buf_[kPackMaxRowBytes] = {};
};

/// A pack read once and shared by the sources of both units (and a depth
/// lookup): it keeps the last kWindowRows rows, so consumers asking for the
/// same instants in turn (the two chips of the board, a few rows apart at
/// most) are served from one read of the file, without heap.
///
/// Each consumer keeps its own cursor and asks `find`; rows are read when a
/// consumer needs one past the newest, and the oldest row is dropped when the
/// window is full. A consumer that falls more than the window behind the
/// newest row (a chip nobody touched for a while; or instants going
/// backwards past the window) gets a *miss* for instants whose row is gone:
/// counted, and PackSampleSource then serves the unit's values of the newest
/// dropped row that had the unit (the chip's registers are only seen at the
/// instant a lagging chip catches up to, which is inside the window again, so
/// what it reads is exact; only a unit absent in the rows there can differ).
/// Instants may go backwards within the window: the answer is still exact.
class PackStream {
 public:
  static constexpr uint32_t kWindowRows = 8;  ///< power of two; ~0.8 KiB of rows

  explicit PackStream(ByteReader& in) : reader_(in) {}
  PackStream(const PackStream&) = delete;
  PackStream& operator=(const PackStream&) = delete;

  /// Read and check the header. `find` does it when first asked, so calling
  /// this is only needed to look at the header (units, rows) before running.
  PackStatus open();

  enum class Find : uint8_t {
    kRow,   ///< `row` is the row CsvSampleSource::row_at would pick
    kMiss,  ///< that row has left the window (counted in misses())
    kEnd,   ///< exhausted: past the last row + half a tick, or the pack failed
  };
  struct Hit {
    Find kind = Find::kEnd;
    uint32_t index = 0;            ///< row index (kRow)
    const PackRow* row = nullptr;  ///< valid until the next find() or md_at() (kRow)
  };
  /// The row for instant `t_ns` by CsvSampleSource's rule: the first row at
  /// or before it; past the last row + half a tick, none; else the nearest,
  /// ties to the earlier. `cursor` is the consumer's own state (start at 0).
  /// After an error the stream ends at the last good row: an instant whose
  /// answer needs a row past it gives kEnd.
  Hit find(int64_t t_ns, uint32_t& cursor);

  /// The md_m of the row `t_ns` maps to (the CSV's md_m column for that
  /// tick, as fw_host::CsvDepthInput gives it); false when that row has none,
  /// is out of the window, or there is no row for t_ns.
  bool md_at(int64_t t_ns, double& md_m);

  /// Values of `unit` in the newest row dropped from the window that had the
  /// unit, or null if none (what a miss serves).
  const PackUnit* carry(int unit) const;

  /// The header (after open()).
  const PackHeader& header() const { return reader_.header(); }
  /// kOk while rows remain, kEnd once all are read, or the error.
  PackStatus status() const { return reader_.status(); }
  const PackReader& reader() const { return reader_; }
  uint32_t rows_read() const { return reader_.rows_read(); }
  uint32_t errors() const { return reader_.errors(); }
  /// Answers that were misses, over all consumers.
  uint32_t misses() const { return misses_; }

 private:
  bool load();
  PackRow& at(uint32_t index) { return window_[index & (kWindowRows - 1)]; }
  uint32_t newest() const { return base_ + count_ - 1; }

  PackReader reader_;
  PackRow window_[kWindowRows];
  uint32_t base_ = 0;   ///< index of the oldest row held
  uint32_t count_ = 0;  ///< rows held
  PackUnit carry_[2];
  bool carry_valid_[2] = {false, false};
  uint32_t misses_ = 0;
  uint32_t md_cursor_ = 0;
};

static_assert((PackStream::kWindowRows & (PackStream::kWindowRows - 1)) == 0 && PackStream::kWindowRows >= 2);

/// One unit of a PackStream as a simulated chip's source: the same answers
/// as fw_host::CsvSampleSource on the CSV the pack was made from (hold the
/// first row before the start; nearest row, ties to the earlier; exhausted
/// past the last row + half a tick; a unit absent in the row leaves `out`
/// untouched), provided the chip's instants do not lag the stream's newest
/// row by more than the window (see PackStream). Several sources (one per
/// unit) share one stream.
class PackSampleSource final : public SampleSource {
 public:
  /// `unit` 0 = A, 1 = B (anything else: always exhausted).
  PackSampleSource(PackStream& stream, int unit) : stream_(stream), unit_(unit) {}
  bool sample_at(int64_t t_ns, PhysicalSample& out) override;

  /// md_m of the row last served; false before the first, after a miss or
  /// the end, or when that row has no md_m.
  bool last_md(double& md_m) const;
  /// Index of the row last served, or -1 (none yet, a miss, or the end).
  int64_t last_row() const { return last_row_; }
  /// Answers that were rows / misses.
  uint32_t served() const { return served_; }
  uint32_t misses() const { return misses_; }
  int unit() const { return unit_; }
  PackStream& stream() { return stream_; }

 private:
  PackStream& stream_;
  int unit_;
  uint32_t cursor_ = 0;
  int64_t last_row_ = -1;
  bool last_has_md_ = false;
  double last_md_ = 0.0;
  uint32_t served_ = 0;
  uint32_t misses_ = 0;
};

}  // namespace hal::sim
