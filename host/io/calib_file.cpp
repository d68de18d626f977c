#include "probe/calib_file.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace probe {

namespace fc = fusion::calib;

bool read_calibration_file(const std::string& path, std::vector<uint8_t>& bytes, fc::CalibrationSet& set,
                           std::string& err) {
  bytes.clear();
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    err = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  struct stat st {};
  if (::fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
    std::fclose(f);
    err = path + ": is a directory, not a calibration blob";
    return false;
  }
  // One byte more than the longest blob tells a longer file from a blob.
  bytes.resize(fc::kMaxBlobSize + 1);
  const size_t n = std::fread(bytes.data(), 1, bytes.size(), f);
  const bool read_bad = std::ferror(f) != 0;
  const int read_errno = errno;
  std::fclose(f);
  bytes.resize(n);
  if (read_bad) {
    err = path + ": cannot read: " + std::strerror(read_errno);
    return false;
  }
  const fc::BlobStatus s = fc::parse(bytes, set);
  if (s != fc::BlobStatus::kOk) {
    err = path + ": not a usable calibration blob: " + fc::to_string(s) +
          ((fc::status_flags(s) & fc::kCalibrationMissing) != 0 ? " (calibration_missing)" : " (calibration_corrupt)");
    return false;
  }
  if (const size_t len = fc::blob_length(bytes); n > len) {
    err = path + ": not a usable calibration blob: bytes after the " + std::to_string(len) +
          "-byte blob (calibration_corrupt)";
    return false;
  }
  return true;
}

}  // namespace probe
