// Tar reader: walks the 512-byte header blocks (layout in tar.hpp).
#include "io/tar.hpp"

#include <charconv>
#include <cstring>

#include "core/error.hpp"

namespace vseg {
namespace {

constexpr std::size_t kBlock = 512;

// NUL/space-terminated string field.
std::string field(const std::uint8_t* b, std::size_t off, std::size_t width) {
  std::size_t len = 0;
  while (len < width && b[off + len] != 0) ++len;
  return std::string(reinterpret_cast<const char*>(b + off), len);
}

// Numeric field: octal digits (leading spaces allowed, ended by NUL or space), or GNU base-256
// (top bit of the first byte set, big-endian two's complement in the remaining bits).
bool number_field(const std::uint8_t* b, std::size_t off, std::size_t width, std::uint64_t& out) {
  out = 0;
  if (b[off] & 0x80) {
    if (b[off] & 0x40) return false;  // negative
    std::uint64_t v = b[off] & 0x3F;
    for (std::size_t i = 1; i < width; ++i) {
      if (v >> 56) return false;  // overflow
      v = (v << 8) | b[off + i];
    }
    out = v;
    return true;
  }
  std::size_t i = 0;
  while (i < width && b[off + i] == ' ') ++i;
  for (; i < width; ++i) {
    std::uint8_t c = b[off + i];
    if (c == 0 || c == ' ') break;
    if (c < '0' || c > '7') return false;
    if (out >> 60) return false;
    out = out * 8 + (c - '0');
  }
  return true;  // an empty field reads as 0
}

bool zero_block(const std::uint8_t* b) {
  for (std::size_t i = 0; i < kBlock; ++i)
    if (b[i]) return false;
  return true;
}

// Header checksum: byte sum with the chksum field taken as 8 spaces (unsigned; some old
// writers used signed bytes, accepted too).
bool checksum_ok(const std::uint8_t* b) {
  std::uint64_t stored;
  if (!number_field(b, 148, 8, stored)) return false;
  std::uint64_t u = 0;
  std::int64_t s = 0;
  for (std::size_t i = 0; i < kBlock; ++i) {
    std::uint8_t c = (i >= 148 && i < 156) ? std::uint8_t(' ') : b[i];
    u += c;
    s += std::int8_t(c);
  }
  return stored == u || std::int64_t(stored) == s;
}

// pax extended header records: "LEN key=value\n".
void parse_pax(const std::uint8_t* d, std::size_t n, std::string& path, std::uint64_t& size, bool& has_size,
               const std::string& what) {
  std::size_t pos = 0;
  while (pos < n) {
    std::size_t sp = pos;
    std::uint64_t len = 0;
    while (sp < n && d[sp] >= '0' && d[sp] <= '9') len = len * 10 + (d[sp++] - '0');
    if (sp >= n || d[sp] != ' ' || len == 0 || len > n - pos) {
      if (d[pos] == 0) return;  // zero padding
      fail(what, "malformed pax extended header");
    }
    std::string rec(reinterpret_cast<const char*>(d + sp + 1), std::size_t(pos + len - sp - 1));
    if (!rec.empty() && rec.back() == '\n') rec.pop_back();
    std::size_t eq = rec.find('=');
    if (eq != std::string::npos) {
      std::string key = rec.substr(0, eq), value = rec.substr(eq + 1);
      if (key == "path") path = value;
      if (key == "size") {
        auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), size);
        if (ec != std::errc() || p != value.data() + value.size()) fail(what, "malformed pax size '" + value + "'");
        has_size = true;
      }
    }
    pos += len;
  }
}

}  // namespace

bool is_tar(const std::uint8_t* data, std::size_t n) {
  return n >= kBlock && !zero_block(data) && checksum_ok(data);
}

std::string tar_basename(const std::string& name) {
  std::string s = name;
  while (!s.empty() && s.back() == '/') s.pop_back();
  std::size_t slash = s.rfind('/');
  return slash == std::string::npos ? s : s.substr(slash + 1);
}

std::vector<TarMember> list_tar(const std::uint8_t* data, std::size_t n, const std::string& what) {
  std::vector<TarMember> out;
  std::string next_name;            // from a GNU 'L' or pax 'x' member
  std::uint64_t next_size = 0;
  bool has_next_size = false;
  std::size_t pos = 0;
  while (pos + kBlock <= n) {
    const std::uint8_t* b = data + pos;
    if (zero_block(b)) break;  // end of archive
    if (!checksum_ok(b)) fail(what, "corrupt tar header at byte " + std::to_string(pos) + " (bad checksum)");
    std::uint64_t size;
    if (!number_field(b, 124, 12, size)) fail(what, "corrupt tar header at byte " + std::to_string(pos) + " (bad size)");
    char type = char(b[156]);
    if (has_next_size && type != 'x' && type != 'L') size = next_size;
    std::size_t data_off = pos + kBlock;
    if (size > n - data_off)
      fail(what, "truncated tar archive (member at byte " + std::to_string(pos) + " needs " + std::to_string(size) +
                     " bytes, " + std::to_string(n - data_off) + " left)");
    std::size_t padded = std::size_t((size + kBlock - 1) / kBlock * kBlock);

    if (type == 'L') {  // GNU long name for the next member
      next_name = field(data, data_off, std::size_t(size));
    } else if (type == 'x') {  // pax extended header for the next member
      parse_pax(data + data_off, std::size_t(size), next_name, next_size, has_next_size, what);
    } else if (type == 'g' || type == 'K') {
      // global pax header / GNU long link name: not needed
    } else {
      TarMember m;
      if (!next_name.empty()) {
        m.name = next_name;
      } else {
        m.name = field(b, 0, 100);
        if (std::memcmp(b + 257, "ustar", 5) == 0) {
          std::string prefix = field(b, 345, 155);
          if (!prefix.empty()) m.name = prefix + "/" + m.name;
        }
      }
      m.type = type;
      m.offset = data_off;
      m.size = std::size_t(size);
      out.push_back(std::move(m));
      next_name.clear();
      has_next_size = false;
    }
    pos = data_off + padded;
    if (pos > n) pos = n;  // last member's padding may be missing
  }
  return out;
}

}  // namespace vseg
