#pragma once
// Sample packs on the host (format: hal/sim/sample_pack.hpp): written from
// sample CSV rows for the Cortex-M4 image, and read back from files.
// Host-only; errors are one line "PATH: reason", nothing throws.
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "hal/sim/sample_pack.hpp"
#include "probe/csv.hpp"

namespace probe {

/// The pack row of a CSV row: every value static_cast<float>, exactly as
/// fw_host::CsvSampleSource casts it for the simulated chip.
hal::sim::PackRow to_pack_row(const SampleRow& row);

/// The header a pack of `rows` gets: units and md present in some row,
/// first and last times. `rows` must not be empty.
hal::sim::PackHeader pack_header_for(const std::vector<SampleRow>& rows);

/// Write `rows` as a sample pack at `path`. Checks what the CSV reader
/// guarantees (at least one row, finite and strictly increasing times,
/// finite md_m, no NaN value); on any failure no file is left behind.
bool write_sample_pack(const std::vector<SampleRow>& rows, const std::string& path, CsvError& err);

/// hal::sim::ByteReader over a file.
class FileByteReader final : public hal::sim::ByteReader {
 public:
  FileByteReader() = default;
  FileByteReader(const FileByteReader&) = delete;
  FileByteReader& operator=(const FileByteReader&) = delete;
  ~FileByteReader();
  bool open(const std::string& path, CsvError& err);
  size_t read(uint8_t* buf, size_t n) override;
  /// A read failed (as opposed to the file ending).
  bool failed() const { return f_ != nullptr && std::ferror(f_) != 0; }

 private:
  std::FILE* f_ = nullptr;
};

/// One line for a failed reader: "PATH: row 17 of 1000: row CRC-32 mismatch".
/// `file` (optional) tells a read error from a short file.
std::string describe_pack_error(const std::string& path, const hal::sim::PackReader& r,
                                const FileByteReader* file = nullptr);

/// Read a whole pack, checking every row. `rows` gets the rows as stored.
bool read_sample_pack(const std::string& path, hal::sim::PackHeader& header,
                      std::vector<hal::sim::PackRow>& rows, CsvError& err);

}  // namespace probe
