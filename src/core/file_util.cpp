#include "core/file_util.hpp"

#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>

#include "core/error.hpp"

namespace vseg {

std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) fail(path, std::string("cannot open for reading (") + std::strerror(errno) + ")");
  std::vector<std::uint8_t> out;
  std::uint8_t buf[1 << 16];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.insert(out.end(), buf, buf + n);
  bool bad = std::ferror(f);
  std::fclose(f);
  if (bad) fail(path, "read error");
  return out;
}

std::string read_file_text(const std::string& path) {
  auto b = read_file_bytes(path);
  return std::string(b.begin(), b.end());
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  tmp_ = path_ + ".tmp." + std::to_string(::getpid());
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (!f_) fail(path_, std::string("cannot open for writing (") + std::strerror(errno) + ")");
}

AtomicFile::~AtomicFile() {
  if (f_) std::fclose(f_);
  if (!committed_) std::remove(tmp_.c_str());
}

void AtomicFile::write(const void* data, std::size_t n) {
  if (n && std::fwrite(data, 1, n, f_) != n)
    fail(path_, std::string("write failed (") + std::strerror(errno) + ")");
}

void AtomicFile::commit() {
  if (committed_) return;
  bool ok = std::fflush(f_) == 0;
  ok = (std::fclose(f_) == 0) && ok;
  f_ = nullptr;
  if (!ok) fail(path_, "write failed while closing");
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
    fail(path_, std::string("cannot rename temporary file (") + std::strerror(errno) + ")");
  committed_ = true;
}

void write_file_atomic(const std::string& path, std::string_view bytes) {
  AtomicFile f(path);
  f.write(bytes);
  f.commit();
}

bool ends_with_nocase(std::string_view s, std::string_view suffix) {
  if (suffix.size() > s.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower((unsigned char)s[s.size() - suffix.size() + i]) !=
        std::tolower((unsigned char)suffix[i]))
      return false;
  return true;
}

std::string file_extension(const std::string& path) {
  std::size_t slash = path.find_last_of('/');
  std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  std::string lower;
  for (char c : base) lower += char(std::tolower((unsigned char)c));
  std::size_t dot = lower.rfind('.');
  if (dot == std::string::npos || dot == 0) return "";
  std::string ext = lower.substr(dot);
  if (ext == ".gz") {
    std::size_t dot2 = lower.rfind('.', dot - 1);
    if (dot2 != std::string::npos && dot2 != 0) return lower.substr(dot2);
  }
  return ext;
}

}  // namespace vseg
