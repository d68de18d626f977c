#include "probe/sample_pack.hpp"

#include "probe/output_file.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

namespace probe {

namespace {

using hal::sim::PackHeader;
using hal::sim::PackRow;
using hal::sim::PackStatus;

hal::sim::PackUnit to_pack_unit(const UnitSample& u) {
  hal::sim::PackUnit p;
  for (size_t k = 0; k < 3; ++k) {
    p.gyro_dps[k] = static_cast<float>(u.gyro_dps[k]);
    p.accel_g[k] = static_cast<float>(u.accel_g[k]);
    p.mag_mgauss[k] = static_cast<float>(u.mag_mgauss[k]);
  }
  p.temp_c = static_cast<float>(u.temp_c);
  return p;
}

bool unit_has_nan(const UnitSample& u) {
  for (size_t k = 0; k < 3; ++k) {
    if (std::isnan(u.gyro_dps[k]) || std::isnan(u.accel_g[k]) || std::isnan(u.mag_mgauss[k])) return true;
  }
  return std::isnan(u.temp_c);
}

std::string row_where(const std::string& path, size_t i, size_t n) {
  return path + ": row " + std::to_string(i) + " of " + std::to_string(n) + ": ";
}

}  // namespace

PackRow to_pack_row(const SampleRow& row) {
  PackRow p;
  p.t_s = row.t_s;
  if (row.md_m) {
    p.flags = static_cast<uint8_t>(p.flags | hal::sim::kPackRowMd);
    p.md_m = *row.md_m;
  }
  if (row.a) {
    p.flags = static_cast<uint8_t>(p.flags | hal::sim::kPackRowUnitA);
    p.unit[0] = to_pack_unit(*row.a);
  }
  if (row.b) {
    p.flags = static_cast<uint8_t>(p.flags | hal::sim::kPackRowUnitB);
    p.unit[1] = to_pack_unit(*row.b);
  }
  return p;
}

PackHeader pack_header_for(const std::vector<SampleRow>& rows) {
  PackHeader h;
  for (const auto& r : rows) {
    if (r.a) h.units = static_cast<uint8_t>(h.units | hal::sim::kPackUnitA);
    if (r.b) h.units = static_cast<uint8_t>(h.units | hal::sim::kPackUnitB);
    if (r.md_m) h.flags = static_cast<uint8_t>(h.flags | hal::sim::kPackHasMd);
  }
  h.row_bytes = static_cast<uint16_t>(hal::sim::pack_row_bytes(h.units));
  h.rows = static_cast<uint32_t>(rows.size());
  if (!rows.empty()) {
    h.t_first_s = rows.front().t_s;
    h.t_last_s = rows.back().t_s;
  }
  return h;
}

bool write_sample_pack(const std::vector<SampleRow>& rows, const std::string& path, CsvError& err) {
  if (rows.empty()) {
    err.message = path + ": no rows to pack";
    return false;
  }
  if (rows.size() > UINT32_MAX) {
    err.message = path + ": too many rows for a sample pack (" + std::to_string(rows.size()) + ")";
    return false;
  }
  // Check everything before creating the file.
  for (size_t i = 0; i < rows.size(); ++i) {
    const SampleRow& r = rows[i];
    if (!std::isfinite(r.t_s)) {
      err.message = row_where(path, i, rows.size()) + "t_s is not finite";
      return false;
    }
    if (i > 0 && !(r.t_s > rows[i - 1].t_s)) {
      err.message = row_where(path, i, rows.size()) + "time does not increase";
      return false;
    }
    if (r.md_m && !std::isfinite(*r.md_m)) {
      err.message = row_where(path, i, rows.size()) + "md_m is not finite";
      return false;
    }
    if ((r.a && unit_has_nan(*r.a)) || (r.b && unit_has_nan(*r.b))) {
      err.message = row_where(path, i, rows.size()) + "a value is NaN";
      return false;
    }
  }
  const PackHeader h = pack_header_for(rows);
  // Written beside the target and renamed onto it: a failed write leaves
  // the previous pack under that name as it was.
  OutputFile out;
  std::string why;
  if (!out.open(path, why)) {
    err.message = path + ": cannot create: " + why;
    return false;
  }
  std::FILE* f = out.get();
  uint8_t head[hal::sim::kPackHeaderBytes];
  hal::sim::encode_pack_header(h, head);
  bool ok = std::fwrite(head, 1, sizeof head, f) == sizeof head;
  uint8_t buf[hal::sim::kPackMaxRowBytes];
  for (size_t i = 0; ok && i < rows.size(); ++i) {
    const size_t n = hal::sim::encode_pack_row(to_pack_row(rows[i]), static_cast<uint32_t>(i), h.units, buf, sizeof buf);
    ok = n == h.row_bytes && std::fwrite(buf, 1, n, f) == n;
  }
  if (!ok) {
    err.message = path + ": write error: " + std::strerror(errno);
    return false;  // out removes the temporary
  }
  if (!out.commit(why)) {
    err.message = path + ": " + why;
    return false;
  }
  return true;
}

FileByteReader::~FileByteReader() {
  if (f_ != nullptr) std::fclose(f_);
}

bool FileByteReader::open(const std::string& path, CsvError& err) {
  if (f_ != nullptr) std::fclose(f_);
  f_ = std::fopen(path.c_str(), "rb");
  if (f_ == nullptr) {
    err.message = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  return true;
}

size_t FileByteReader::read(uint8_t* buf, size_t n) {
  if (f_ == nullptr) return 0;
  return std::fread(buf, 1, n, f_);
}

std::string describe_pack_error(const std::string& path, const hal::sim::PackReader& r, const FileByteReader* file) {
  const PackStatus s = r.status();
  if (file != nullptr && file->failed()) return path + ": read error";
  if (r.error_in_header()) {
    if (s == PackStatus::kTruncated) {
      if (r.truncated_got() == 0) return path + ": empty file (not a sample pack)";
      return path + ": file ends inside the header (" + std::to_string(r.truncated_got()) + " of " +
             std::to_string(hal::sim::kPackHeaderBytes) + " bytes)";
    }
    if (s == PackStatus::kBadVersion) {
      return path + ": header: sample pack version " + std::to_string(r.header().version) + ", this reader knows " +
             std::to_string(hal::sim::kPackVersion);
    }
    return path + ": header: " + hal::sim::to_string(s);
  }
  const std::string rows = std::to_string(r.header().rows);
  switch (s) {
    case PackStatus::kTruncated:
      if (r.truncated_got() == 0) {
        return path + ": truncated: file ends after " + std::to_string(r.rows_read()) + " of " + rows + " rows";
      }
      return path + ": truncated: file ends inside row " + std::to_string(r.error_row()) + " of " + rows + " (" +
             std::to_string(r.truncated_got()) + " of " + std::to_string(r.header().row_bytes) + " bytes)";
    case PackStatus::kTrailingData:
      return path + ": data after the last of " + rows + " rows";
    case PackStatus::kBadHeader:
      return path + ": header does not match the rows (units or md_m present)";
    case PackStatus::kOk:
    case PackStatus::kEnd:
      return path + ": " + hal::sim::to_string(s);
    default:
      return path + ": row " + std::to_string(r.error_row()) + " of " + rows + ": " + hal::sim::to_string(s);
  }
}

bool read_sample_pack(const std::string& path, PackHeader& header, std::vector<PackRow>& rows, CsvError& err) {
  rows.clear();
  FileByteReader file;
  if (!file.open(path, err)) return false;
  hal::sim::PackReader reader(file);
  reader.open();
  PackRow row;
  while (reader.next(row) == PackStatus::kOk) rows.push_back(row);
  header = reader.header();
  if (reader.status() != PackStatus::kEnd) {
    err.message = describe_pack_error(path, reader, &file);
    return false;
  }
  return true;
}

}  // namespace probe
