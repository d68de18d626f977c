#include "probe/line_source.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <vector>

#include <zlib.h>

namespace probe {

struct LineSource::Impl {
  LineLimits limits;
  std::FILE* f = nullptr;
  bool gzip = false;
  z_stream z{};
  bool z_init = false;
  bool in_eof = false;
  bool stream_end = false;
  std::vector<char> in, out;
  size_t out_pos = 0, out_len = 0;
  size_t total = 0;  // bytes handed out so far, newlines included
  size_t line_no = 0;
  bool newline = false;  // the line handed out last ended with '\n'
  int open_errno = 0;
  std::string error;

  ~Impl() {
    if (z_init) inflateEnd(&z);
    if (f) std::fclose(f);
  }

  // Refill out; false at the end or on an error.
  bool fill() {
    out_pos = out_len = 0;
    if (!error.empty()) return false;
    if (!gzip) {
      out_len = std::fread(out.data(), 1, out.size(), f);
      if (out_len == 0 && std::ferror(f)) error = std::string("read error: ") + std::strerror(errno);
      return out_len > 0;
    }
    while (true) {
      if (z.avail_in == 0 && !in_eof) {
        const size_t n = std::fread(in.data(), 1, in.size(), f);
        if (n == 0) {
          if (std::ferror(f)) {
            error = std::string("read error: ") + std::strerror(errno);
            return false;
          }
          in_eof = true;
        }
        z.next_in = reinterpret_cast<Bytef*>(in.data());
        z.avail_in = static_cast<uInt>(n);
      }
      if (stream_end) {
        // After a member: another one, or the end (bytes that do not start
        // a gzip member are ignored, as gzip -d does with trailing zeros).
        if (z.avail_in == 0) return false;
        if (z.next_in[0] != 0x1f) return false;
        if (inflateReset(&z) != Z_OK) {
          error = "cannot restart the gzip decoder";
          return false;
        }
        stream_end = false;
      }
      if (z.avail_in == 0 && in_eof) {
        error = "gzip data truncated (the file ends inside the compressed stream)";
        return false;
      }
      z.next_out = reinterpret_cast<Bytef*>(out.data());
      z.avail_out = static_cast<uInt>(out.size());
      const int rc = inflate(&z, Z_NO_FLUSH);
      out_len = out.size() - z.avail_out;
      if (rc == Z_STREAM_END) {
        stream_end = true;
      } else if (rc != Z_OK && rc != Z_BUF_ERROR) {
        error = std::string("corrupt gzip data (") + (z.msg ? z.msg : "zlib error " + std::to_string(rc)) + ")";
        out_len = 0;
        return false;
      }
      if (out_len > 0) return true;
    }
  }
};

LineSource::LineSource(LineLimits limits) : impl_(std::make_unique<Impl>()) { impl_->limits = limits; }

LineSource::~LineSource() = default;

bool LineSource::open(const std::string& path, std::string& err) {
  Impl& s = *impl_;
  s.f = std::fopen(path.c_str(), "rb");
  if (!s.f) {
    s.open_errno = errno;
    err = path + ": cannot open: " + std::strerror(s.open_errno);
    return false;
  }
  s.in.resize(64 * 1024);
  s.out.resize(256 * 1024);
  // Peek at the first two bytes (kept: no seek, so pipes work).
  unsigned char magic[2] = {0, 0};
  const size_t n = std::fread(magic, 1, 2, s.f);
  if (n < 2 && std::ferror(s.f)) {
    err = path + ": read error: " + std::strerror(errno);
    return false;
  }
  s.gzip = s.limits.gzip && n == 2 && magic[0] == 0x1f && magic[1] == 0x8b;
  if (s.gzip) {
    s.z = z_stream{};
    if (inflateInit2(&s.z, 15 + 16) != Z_OK) {  // 15 + 16: a gzip wrapper, the largest window
      err = path + ": cannot start the gzip decoder";
      return false;
    }
    s.z_init = true;
    std::memcpy(s.in.data(), magic, 2);
    s.z.next_in = reinterpret_cast<Bytef*>(s.in.data());
    s.z.avail_in = 2;
  } else {
    std::memcpy(s.out.data(), magic, n);
    s.out_len = n;
  }
  return true;
}

bool LineSource::gzip() const { return impl_->gzip; }

const std::string& LineSource::error() const { return impl_->error; }

size_t LineSource::line_number() const { return impl_->line_no; }

int LineSource::open_errno() const { return impl_->open_errno; }

bool LineSource::ended_with_newline() const { return impl_->newline; }

bool LineSource::read_line(std::string& line) {
  Impl& s = *impl_;
  line.clear();
  if (!s.error.empty()) return false;
  bool any = false;
  while (true) {
    if (s.out_pos == s.out_len && !s.fill()) {
      if (any && s.error.empty()) {
        ++s.line_no;
        s.newline = false;
      }
      return any && s.error.empty();
    }
    const char* start = s.out.data() + s.out_pos;
    const size_t avail = s.out_len - s.out_pos;
    const void* nl = std::memchr(start, '\n', avail);
    const size_t take = nl ? static_cast<size_t>(static_cast<const char*>(nl) - start) : avail;
    if (line.size() + take > s.limits.max_line_bytes) {
      s.error = "a line longer than " + std::to_string(s.limits.max_line_bytes) + " bytes (not " +
                s.limits.what + ")";
      line.clear();
      return false;
    }
    s.total += take + (nl ? 1 : 0);
    if (s.limits.max_total_bytes != 0 && s.total > s.limits.max_total_bytes) {
      s.error = "the file is longer than " + std::to_string(s.limits.max_total_bytes) + " bytes (not " + s.limits.what + ")";
      line.clear();
      return false;
    }
    line.append(start, take);
    any = true;
    s.out_pos += take;
    if (nl) {
      ++s.out_pos;
      ++s.line_no;
      s.newline = true;
      return true;
    }
  }
}

bool read_text_file(const std::string& path, const TextFileLimits& limits, std::string& text, std::string& err) {
  text.clear();
  LineSource src(LineLimits{limits.max_line_bytes, limits.max_bytes, false, limits.what});
  if (!src.open(path, err)) {
    if (src.open_errno() != 0) err = path + ": " + std::strerror(src.open_errno());
    return false;
  }
  std::string line;
  while (src.read_line(line)) {
    text += line;
    text += '\n';
  }
  if (!src.error().empty()) {
    err = path + ":" + std::to_string(src.line_number() + 1) + ": " + src.error();
    text.clear();
    return false;
  }
  return true;
}

std::string toml_text_problem(std::string_view text) {
  size_t line = 1;
  const auto at = [&](const char* what, unsigned char b) {
    char buf[80];
    std::snprintf(buf, sizeof buf, "line %zu: byte 0x%02X %s", line, b, what);
    return std::string(buf);
  };
  for (size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    if (b < 0x80) {
      if (b == '\n') ++line;
      if ((b < 0x20 && b != '\t' && b != '\n' && b != '\r') || b == 0x7f) return at("is a control character", b);
      ++i;
      continue;
    }
    // Lead byte: the sequence's length and the smallest code point it may
    // stand for (anything shorter is an overlong form).
    size_t n;
    uint32_t cp, min;
    if ((b & 0xE0) == 0xC0) {
      n = 2, cp = b & 0x1Fu, min = 0x80;
    } else if ((b & 0xF0) == 0xE0) {
      n = 3, cp = b & 0x0Fu, min = 0x800;
    } else if ((b & 0xF8) == 0xF0) {
      n = 4, cp = b & 0x07u, min = 0x10000;
    } else {
      return at("is not UTF-8", b);
    }
    if (i + n > text.size()) return at("starts a UTF-8 sequence the text ends inside", b);
    for (size_t k = 1; k < n; ++k) {
      const auto c = static_cast<unsigned char>(text[i + k]);
      if ((c & 0xC0) != 0x80) return at("is not UTF-8", c);
      cp = cp << 6 | (c & 0x3Fu);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return at("starts no valid UTF-8 character", b);
    i += n;
  }
  // Outside strings and comments TOML is ASCII: a non-ASCII character there
  // is an error anyway, and toml++ 3.3 reaches undefined behaviour on some
  // of them (its whitespace test on U+00A7, for one) before it says so.
  line = 1;
  enum class In { kCode, kComment, kBasic, kLiteral, kMultiBasic, kMultiLiteral } in = In::kCode;
  const auto starts = [&](size_t i, const char* three) { return text.compare(i, 3, three) == 0; };
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    switch (in) {
      case In::kCode:
        if (c == '#') {
          in = In::kComment;
        } else if (starts(i, "\"\"\"")) {
          in = In::kMultiBasic, i += 2;
        } else if (starts(i, "'''")) {
          in = In::kMultiLiteral, i += 2;
        } else if (c == '"') {
          in = In::kBasic;
        } else if (c == '\'') {
          in = In::kLiteral;
        } else if (static_cast<unsigned char>(c) >= 0x80) {
          return at("is a non-ASCII character outside a string or comment", static_cast<unsigned char>(c));
        }
        break;
      case In::kComment:
        if (c == '\n') in = In::kCode;
        break;
      case In::kBasic:
        if (c == '\\') {
          if (i + 1 < text.size() && text[i + 1] == '\n') ++line;
          ++i;
        } else if (c == '"' || c == '\n') {
          in = In::kCode;
        }
        break;
      case In::kLiteral:
        if (c == '\'' || c == '\n') in = In::kCode;
        break;
      case In::kMultiBasic:
        if (c == '\\') {
          if (i + 1 < text.size() && text[i + 1] == '\n') ++line;
          ++i;
        } else if (starts(i, "\"\"\"")) {
          i += 2;
          while (i + 1 < text.size() && text[i + 1] == '"') ++i;  // up to two quotes of content
          in = In::kCode;
        }
        break;
      case In::kMultiLiteral:
        if (starts(i, "'''")) {
          i += 2;
          while (i + 1 < text.size() && text[i + 1] == '\'') ++i;
          in = In::kCode;
        }
        break;
    }
  }
  return "";
}

}  // namespace probe
