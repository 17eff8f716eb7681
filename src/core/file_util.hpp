// Whole-file I/O and safe output.
//
// Every writer in the project goes through AtomicFile: bytes are written to
// "<path>.tmp.<pid>" and renamed onto <path> only by commit(), so a failure part-way
// (an exception, a full disk) never leaves a half-written output behind.
#pragma once
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace vseg {

// Reads the whole file; throws Error("<path>: cannot open ...") when it cannot, and refuses
// anything but a regular file (a FIFO, /dev/zero, a directory) without opening it.
std::vector<std::uint8_t> read_file_bytes(const std::string& path);
std::string read_file_text(const std::string& path);

// Writes `path` through a temporary `path.tmp.<pid>` renamed onto it by commit(): the path
// holds the old file or the complete new one, never a part. The temporary is removed when
// the object dies uncommitted, and by SIGINT / SIGTERM / SIGHUP (the default action then
// follows: the process ends as the signal would have ended it).
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();  // removes the temporary unless committed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const void* data, std::size_t n);
  void write(std::string_view s) { write(s.data(), s.size()); }
  // Flushes, closes and renames onto the final path; throws Error on any I/O failure.
  void commit();
  const std::string& path() const { return path_; }

 private:
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
  bool committed_ = false;
  int slot_ = -1;  // in the table of temporaries a SIGINT / SIGTERM / SIGHUP removes
};

// Writes bytes to path atomically.
void write_file_atomic(const std::string& path, std::string_view bytes);

// Lower-cased file extension including compound ".nii.gz"-style ones: "file.NII.GZ" -> ".nii.gz".
std::string file_extension(const std::string& path);
bool ends_with_nocase(std::string_view s, std::string_view suffix);

}  // namespace vseg
