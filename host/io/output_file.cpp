#include "probe/output_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace probe {

OutputFile::~OutputFile() { discard(); }

bool OutputFile::open(const std::string& path, std::string& err) {
  discard();
  path_ = path;
  temp_.clear();
  if (path.empty()) {
    err = "empty output file name";
    return false;
  }
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) {
      err = "is a directory";
      return false;
    }
    if (!S_ISREG(st.st_mode)) {
      f_ = std::fopen(path.c_str(), "wb");
      if (f_ == nullptr) {
        err = std::strerror(errno);
        return false;
      }
      return true;
    }
  }
  // NAME.tmp-XXXXXX in the target's folder: a rename within one file
  // system replaces the target in one step.
  std::string pattern = path + ".tmp-XXXXXX";
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0) {
    err = std::strerror(errno);
    return false;
  }
  // mkstemp makes the file 0600; the target gets what fopen would give it.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  (void)::fchmod(fd, 0666 & ~mask);
  f_ = ::fdopen(fd, "wb");
  if (f_ == nullptr) {
    err = std::strerror(errno);
    ::close(fd);
    ::unlink(name.data());
    return false;
  }
  temp_ = name.data();
  return true;
}

bool OutputFile::commit(std::string& err) {
  if (f_ == nullptr) return true;
  const bool write_bad = std::fflush(f_) != 0 || std::ferror(f_) != 0;
  const int write_errno = errno;
  const bool close_bad = std::fclose(f_) != 0;
  const int close_errno = errno;
  f_ = nullptr;
  if (write_bad || close_bad) {
    err = std::string("write error: ") + std::strerror(write_bad ? write_errno : close_errno);
    if (!temp_.empty()) ::unlink(temp_.c_str());
    temp_.clear();
    return false;
  }
  if (!temp_.empty() && std::rename(temp_.c_str(), path_.c_str()) != 0) {
    err = std::string("cannot rename the temporary file onto it: ") + std::strerror(errno);
    ::unlink(temp_.c_str());
    temp_.clear();
    return false;
  }
  temp_.clear();
  return true;
}

void OutputFile::discard() {
  if (f_ != nullptr) std::fclose(f_);
  f_ = nullptr;
  if (!temp_.empty()) ::unlink(temp_.c_str());
  temp_.clear();
}

}  // namespace probe
