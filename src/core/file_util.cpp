#include "core/file_util.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>

#include <cctype>
#include <cerrno>
#include <cstring>

#include "core/error.hpp"

namespace vseg {

std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  // A FIFO would block the open until a writer comes, /dev/zero never ends: only regular
  // files are read (stat first, so that neither is opened).
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    fail(path, S_ISDIR(st.st_mode)    ? "is a directory, not a file"
               : S_ISFIFO(st.st_mode) ? "is a FIFO, not a regular file"
               : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "is a device, not a regular file"
                                                              : "is not a regular file");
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

namespace {

// The temporaries of the live AtomicFiles, for the SIGINT / SIGTERM / SIGHUP handler: it
// unlinks them (async-signal-safe: lock-free atomics and unlink only), then lets the
// signal end the process as it would have. Installed with the first AtomicFile, for the
// signals whose disposition is still the default (a program or `nohup` that chose its own
// keeps it).
constexpr int kLiveSlots = 256;
std::atomic<const char*> g_live[kLiveSlots];

extern "C" void remove_temporaries_and_die(int sig) {
  for (auto& slot : g_live)
    if (const char* p = slot.load()) ::unlink(p);
  ::raise(sig);  // SA_RESETHAND restored the default action: delivered when the handler returns
}

int register_temporary(const char* path) {
  static const bool installed = [] {
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
      struct sigaction old {};
      if (::sigaction(sig, nullptr, &old) != 0 || old.sa_handler != SIG_DFL) continue;
      struct sigaction sa {};
      sa.sa_handler = remove_temporaries_and_die;
      sigemptyset(&sa.sa_mask);
      sa.sa_flags = SA_RESETHAND;
      ::sigaction(sig, &sa, nullptr);
    }
    return true;
  }();
  (void)installed;
  for (int i = 0; i < kLiveSlots; ++i) {
    const char* expected = nullptr;
    if (g_live[i].compare_exchange_strong(expected, path)) return i;
  }
  return -1;  // more than kLiveSlots files open at once: this one is not cleaned on a signal
}

void unregister_temporary(int slot) {
  if (slot >= 0) g_live[slot].store(nullptr);
}

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  tmp_ = path_ + ".tmp." + std::to_string(::getpid());
  slot_ = register_temporary(tmp_.c_str());
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (!f_) {
    unregister_temporary(slot_);
    fail(path_, std::string("cannot open for writing (") + std::strerror(errno) + ")");
  }
}

AtomicFile::~AtomicFile() {
  if (f_) std::fclose(f_);
  if (!committed_) std::remove(tmp_.c_str());
  unregister_temporary(slot_);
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
  unregister_temporary(slot_);
  slot_ = -1;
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
