// Internal to the mesh I/O family (src/io/*_io.cpp): the per-format entry points that
// mesh_io.cpp dispatches to, and the small text / binary helpers they share.
//
// Conventions shared by every format file:
//  - Text numbers are written with std::to_chars' shortest round-trip form: parsing the
//    text gives back the identical double (same guarantee as printf "%.17g", fewer digits).
//  - Text numbers are parsed with std::from_chars (locale-independent, correctly rounded),
//    so a written file reads back bit-exactly.
//  - Every reader error is "<path>: <problem>" (vseg::fail) with the line or element
//    number where one is known; element and line numbers in messages are 1-based.
//  - Writers receive meshes already checked by validate_tri_mesh / validate_tet_mesh.
#pragma once
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "core/mesh.hpp"
#include "io/mesh_io.hpp"

namespace vseg::meshio {

// ---- per-format entry points (one .cpp per family) -------------------------------------
// vtk_io.cpp: VTU (XML, appended raw binary or ASCII, optional zlib) and legacy .vtk.
void write_vtu(const std::string& path, const TriMesh& mesh, const MeshWriteOptions& opt);
void write_vtu(const std::string& path, const TetMesh& mesh, const MeshWriteOptions& opt);
void write_vtk_legacy(const std::string& path, const TriMesh& mesh, const MeshWriteOptions& opt);
void write_vtk_legacy(const std::string& path, const TetMesh& mesh, const MeshWriteOptions& opt);
// gmsh_io.cpp: .msh 4.1 / 2.2 ASCII.
void write_msh(const std::string& path, const TriMesh& mesh, const MeshWriteOptions& opt);
void write_msh(const std::string& path, const TetMesh& mesh, const MeshWriteOptions& opt);
TriMesh read_msh_tri(const std::string& path);
TetMesh read_msh_tet(const std::string& path);
// medit_io.cpp: .mesh (MeshVersionFormatted 2).
void write_medit(const std::string& path, const TriMesh& mesh);
void write_medit(const std::string& path, const TetMesh& mesh);
TriMesh read_medit_tri(const std::string& path);
TetMesh read_medit_tet(const std::string& path);
// tetgen_io.cpp: BASE.node + BASE.ele.
void write_tetgen(const std::string& path, const TetMesh& mesh);
// stl_io.cpp, ply_io.cpp, obj_io.cpp, off_io.cpp.
void write_stl(const std::string& path, const TriMesh& mesh, bool binary);
TriMesh read_stl(const std::string& path);
void write_ply(const std::string& path, const TriMesh& mesh, bool binary);
TriMesh read_ply(const std::string& path);
void write_obj(const std::string& path, const TriMesh& mesh);
TriMesh read_obj(const std::string& path);
void write_off(const std::string& path, const TriMesh& mesh);
TriMesh read_off(const std::string& path);

// mesh_io.cpp: contract checks before writing (index range, label/scalar sizes, finite
// coordinates); throw "<path>: cannot write: ..." naming the offending element.
void validate_tri_mesh(const std::string& path, const TriMesh& mesh);
void validate_tet_mesh(const std::string& path, const TetMesh& mesh);

// ---- buffered output ----------------------------------------------------------------------
// Collects bytes and hands them to the AtomicFile in ~1 MiB chunks.
class OutBuffer {
 public:
  explicit OutBuffer(AtomicFile& f) : f_(f) { buf_.reserve(kChunk + 256); }
  void put(std::string_view s) {
    buf_.append(s);
    if (buf_.size() >= kChunk) flush();
  }
  void put(char c) {
    buf_.push_back(c);
    if (buf_.size() >= kChunk) flush();
  }
  void raw(const void* p, std::size_t n) {
    if (n >= kChunk) {
      flush();
      f_.write(p, n);
      return;
    }
    buf_.append(static_cast<const char*>(p), n);
    if (buf_.size() >= kChunk) flush();
  }
  // Shortest text that parses back to exactly x.
  void num(double x) {
    char tmp[32];
    auto r = std::to_chars(tmp, tmp + sizeof tmp, x);
    put(std::string_view(tmp, std::size_t(r.ptr - tmp)));
  }
  void num(std::int64_t x) {
    char tmp[24];
    auto r = std::to_chars(tmp, tmp + sizeof tmp, x);
    put(std::string_view(tmp, std::size_t(r.ptr - tmp)));
  }
  void num(std::uint64_t x) {
    char tmp[24];
    auto r = std::to_chars(tmp, tmp + sizeof tmp, x);
    put(std::string_view(tmp, std::size_t(r.ptr - tmp)));
  }
  void num(std::int32_t x) { num(std::int64_t(x)); }
  void num(std::uint32_t x) { num(std::uint64_t(x)); }
  void flush() {
    f_.write(buf_.data(), buf_.size());
    buf_.clear();
  }
  // Flushes and renames the file onto its final path.
  void commit() {
    flush();
    f_.commit();
  }

 private:
  static constexpr std::size_t kChunk = 1 << 20;
  AtomicFile& f_;
  std::string buf_;
};

// ---- byte order ----------------------------------------------------------------------------
template <class T>
inline T byteswap_value(T v) {
  static_assert(std::is_trivially_copyable_v<T>);
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  std::memcpy(&v, b, sizeof(T));
  return v;
}
// Value stored in the given byte order at p (p need not be aligned).
template <class T>
inline T load_as(const std::uint8_t* p, bool big_endian) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if (big_endian != (std::endian::native == std::endian::big)) v = byteswap_value(v);
  return v;
}
template <class T>
inline void store_as(std::uint8_t* p, T v, bool big_endian) {
  if (big_endian != (std::endian::native == std::endian::big)) v = byteswap_value(v);
  std::memcpy(p, &v, sizeof(T));
}

// ---- text input -----------------------------------------------------------------------------
// A cursor over a whole file held in memory, counting lines (1-based) for messages.
// Token functions skip white space (and, when comment != 0, from `comment` to end of line)
// across line breaks; line functions work on one physical line at a time.
class TextCursor {
 public:
  TextCursor(std::string path, std::string_view text, char comment = 0)
      : path_(std::move(path)), s_(text), comment_(comment) {}

  const std::string& path() const { return path_; }
  std::size_t line() const { return line_; }
  std::size_t pos() const { return p_; }
  std::string_view text() const { return s_; }
  void seek(std::size_t p) { p_ = p; }
  void seek(std::size_t p, std::size_t line) { p_ = p, line_ = line; }

  // Skips white space and comments; true if a token follows.
  bool skip_space() {
    while (p_ < s_.size()) {
      char c = s_[p_];
      if (c == '\n') {
        ++line_;
        ++p_;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
        ++p_;
      } else if (comment_ && c == comment_) {
        while (p_ < s_.size() && s_[p_] != '\n') ++p_;
      } else {
        return true;
      }
    }
    return false;
  }
  bool at_end() { return !skip_space(); }

  // Next white-space separated token; empty at end of file.
  std::string_view next_token() {
    if (!skip_space()) return {};
    std::size_t b = p_;
    while (p_ < s_.size() && !is_space(s_[p_]) && !(comment_ && s_[p_] == comment_)) ++p_;
    return s_.substr(b, p_ - b);
  }
  // Next token, or "truncated file" naming what was expected.
  std::string_view token(std::string_view what) {
    auto t = next_token();
    if (t.empty()) fail(path_, "truncated file (expected " + std::string(what) + ")");
    return t;
  }
  double real(std::string_view what) {
    auto t = token(what);
    double v;
    if (!parse_real(t, v)) bad_number(what, t);
    return v;
  }
  // A real that must be finite (coordinates).
  double finite_real(std::string_view what) {
    double v = real(what);
    if (!std::isfinite(v)) fail(path_, "line " + std::to_string(line_) + ": non-finite value for " + std::string(what));
    return v;
  }
  long long integer(std::string_view what) {
    auto t = token(what);
    long long v;
    if (!parse_int(t, v)) bad_number(what, t);
    return v;
  }
  // A count: an integer in [0, limit].
  std::uint64_t count(std::string_view what, std::uint64_t limit = 0xffffffffu) {
    long long v = integer(what);
    if (v < 0 || std::uint64_t(v) > limit)
      fail(path_, "line " + std::to_string(line_) + ": invalid " + std::string(what) + " " + std::to_string(v));
    return std::uint64_t(v);
  }
  // Bytes after the cursor.
  std::size_t remaining() const { return s_.size() - std::min(p_, s_.size()); }
  // A declared count of records that each need at least min_bytes of text must fit in
  // the rest of the file; refuses absurd counts before anything is allocated.
  void require_room(std::uint64_t n, std::size_t min_bytes, std::string_view what) {
    if (n > remaining() / min_bytes)
      fail(path_, "truncated file (" + std::to_string(n) + " " + std::string(what) + " declared at line " +
                      std::to_string(line_) + ", but only " + std::to_string(remaining()) + " bytes follow)");
  }
  // Expects the exact keyword (case-sensitive) as the next token.
  void expect(std::string_view keyword) {
    auto t = next_token();
    if (t != keyword)
      fail(path_, "line " + std::to_string(line_) + ": expected '" + std::string(keyword) + "', found '" +
                      std::string(t.empty() ? "end of file" : t) + "'");
  }
  // Skips the rest of the current line including its '\n'.
  void skip_line() {
    while (p_ < s_.size() && s_[p_] != '\n') ++p_;
    if (p_ < s_.size()) {
      ++p_;
      ++line_;
    }
  }
  // Reads the next physical line (without '\r\n'); false at end of file.
  // line() is the number of the line returned.
  bool next_line(std::string_view& out) {
    if (p_ >= s_.size()) return false;
    if (started_line_) ++line_;
    started_line_ = true;
    std::size_t b = p_;
    while (p_ < s_.size() && s_[p_] != '\n') ++p_;
    std::size_t e = p_;
    if (p_ < s_.size()) ++p_;
    if (e > b && s_[e - 1] == '\r') --e;
    out = s_.substr(b, e - b);
    return true;
  }

  [[noreturn]] void bad_number(std::string_view what, std::string_view t) {
    fail(path_, "line " + std::to_string(line_) + ": expected a number for " + std::string(what) + ", found '" +
                    std::string(t.substr(0, 40)) + "'");
  }

  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
  static bool parse_real(std::string_view t, double& v) {
    const char* b = t.data();
    const char* e = b + t.size();
    if (b != e && *b == '+') ++b;  // from_chars does not accept a leading '+'
    auto r = std::from_chars(b, e, v);
    return r.ec == std::errc() && r.ptr == e;
  }
  static bool parse_int(std::string_view t, long long& v) {
    const char* b = t.data();
    const char* e = b + t.size();
    if (b != e && *b == '+') ++b;
    auto r = std::from_chars(b, e, v);
    return r.ec == std::errc() && r.ptr == e;
  }

 private:
  std::string path_;
  std::string_view s_;
  char comment_;
  std::size_t p_ = 0;
  std::size_t line_ = 1;
  bool started_line_ = false;
};

// Splits a line into white-space separated tokens (appends to out; out is cleared first).
inline void split_tokens(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && TextCursor::is_space(line[i])) ++i;
    std::size_t b = i;
    while (i < line.size() && !TextCursor::is_space(line[i])) ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
}

inline std::string lower_ascii(std::string_view s) {
  std::string r(s);
  for (char& c : r)
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  return r;
}

// ---- exact vertex welding ---------------------------------------------------------------
// Open-addressing hash from coordinates to point index: points whose coordinates compare
// equal (x == x' && y == y' && z == z', so -0.0 welds with +0.0) share one index.
// Used by the STL reader, whose facets repeat every corner.
class VertexWelder {
 public:
  explicit VertexWelder(Points& pts, std::size_t expected) : pts_(pts) {
    std::size_t cap = 16;
    while (cap < expected * 2) cap <<= 1;
    slot_.assign(cap, kEmpty);
  }
  std::uint32_t insert(double x, double y, double z) {
    if ((pts_.size() + 1) * 2 > slot_.size()) grow();
    std::size_t mask = slot_.size() - 1;
    for (std::size_t h = hash(x, y, z) & mask;; h = (h + 1) & mask) {
      std::uint32_t v = slot_[h];
      if (v == kEmpty) {
        v = std::uint32_t(pts_.size());
        pts_.x.push_back(x);
        pts_.y.push_back(y);
        pts_.z.push_back(z);
        slot_[h] = v;
        return v;
      }
      if (pts_.x[v] == x && pts_.y[v] == y && pts_.z[v] == z) return v;
    }
  }

 private:
  static constexpr std::uint32_t kEmpty = 0xffffffffu;
  static std::uint64_t bits(double d) {
    if (d == 0.0) d = 0.0;  // -0.0 and +0.0 hash alike
    return std::bit_cast<std::uint64_t>(d);
  }
  static std::size_t hash(double x, double y, double z) {
    std::uint64_t h = bits(x) * 0x9E3779B97F4A7C15ull;
    h ^= bits(y) + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2);
    h ^= bits(z) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= h >> 31;
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 29;
    return std::size_t(h);
  }
  void grow() {
    std::vector<std::uint32_t> old;
    old.swap(slot_);
    slot_.assign(old.size() * 2, kEmpty);
    std::size_t mask = slot_.size() - 1;
    for (std::uint32_t v : old) {
      if (v == kEmpty) continue;
      std::size_t h = hash(pts_.x[v], pts_.y[v], pts_.z[v]) & mask;
      while (slot_[h] != kEmpty) h = (h + 1) & mask;
      slot_[h] = v;
    }
  }
  Points& pts_;
  std::vector<std::uint32_t> slot_;
};

// Checks a 1-based or 0-based index read from a file and returns it 0-based.
inline std::uint32_t checked_index(const std::string& path, long long idx, long long base, std::size_t n,
                                   const char* element, std::size_t element_no) {
  long long i = idx - base;
  if (i < 0 || std::uint64_t(i) >= n)
    fail(path, std::string(element) + " " + std::to_string(element_no) + ": vertex index " + std::to_string(idx) +
                   " out of range (" + std::to_string(n) + " vertices" +
                   (base ? ", indices start at " + std::to_string(base) : std::string()) + ")");
  return std::uint32_t(i);
}

}  // namespace vseg::meshio
