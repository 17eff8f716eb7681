// Reading tar archives held in memory (POSIX ustar, GNU and pax variants).
//
// A tar archive is a sequence of 512-byte header blocks, each followed by the member's data
// padded to a multiple of 512 bytes, and ended by two zero blocks. Header fields used here
// (byte offset, width): name 0/100, size 124/12 (octal, or GNU base-256 when the top bit of
// the first byte is set), chksum 148/8, typeflag 156/1, magic 257/6 ("ustar"), prefix 345/155
// (ustar: full name = prefix + "/" + name). Long names: a GNU 'L' member holds the name of
// the next member; a pax 'x' member holds "LEN key=value\n" records whose "path" and "size"
// override the next header's fields. Global pax headers ('g') and GNU 'K' long link names
// are skipped.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace vseg {

struct TarMember {
  std::string name;           // full path inside the archive, as stored
  char type = '0';            // '0' (or '\0') regular file, '5' directory, '2' symlink, ...
  std::size_t offset = 0;     // byte offset of the data in the archive buffer
  std::size_t size = 0;       // data size in bytes
  bool is_file() const { return type == '0' || type == '\0' || type == '7'; }
};

// True when the first block is a tar header (valid checksum).
bool is_tar(const std::uint8_t* data, std::size_t n);

// Lists the members of an archive. Throws Error("<what>: ...") on a bad header checksum or a
// member running past the end of the buffer (truncated archive).
std::vector<TarMember> list_tar(const std::uint8_t* data, std::size_t n, const std::string& what);

// Last path component: "tmpx/main.plist" -> "main.plist".
std::string tar_basename(const std::string& name);

}  // namespace vseg
