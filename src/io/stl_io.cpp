// STL, binary and ASCII.
//
// Binary: 80-byte header, uint32 #F, then per facet 12 float32 (normal, 3 corners) and a
// uint16 attribute, little endian; 84 + 50 #F bytes. Binary STL is float32 by definition:
// coordinates are rounded to the nearest float on writing, so a binary round trip is
// float-exact, not double-exact. The written normal is the unit normal of the corners
// (right-hand rule), 0 for a degenerate facet; the attribute is 0. face_label is not stored.
// ASCII (keywords read case-insensitively): "solid vseg" / facet normal / outer loop / 3 vertex lines / endloop / endfacet /
// "endsolid vseg", coordinates in shortest round-trip form (double-exact).
//
// Reading:
//  - binary vs ASCII: a file whose size is exactly 84 + 50 * (uint32 at byte 80) is binary
//    (many binary files start with "solid" in their header), unless it is entirely
//    printable text starting with "solid"; otherwise a file starting with "solid" is ASCII,
//    anything else is binary and must have the exact binary size.
//  - normals are ignored (recomputed by whoever needs them).
//  - corners are welded exactly: corners with equal coordinates (the same float for binary,
//    the same parsed double for ASCII; -0 equals +0) become one point, numbered in order of
//    first appearance, so a closed STL reads back as a closed indexed mesh.
#include <cctype>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "io/mesh_io_detail.hpp"

namespace vseg::meshio {

namespace {

Vec3 unit_normal(const Vec3& a, const Vec3& b, const Vec3& c) {
  double ux = b.x - a.x, uy = b.y - a.y, uz = b.z - a.z;
  double vx = c.x - a.x, vy = c.y - a.y, vz = c.z - a.z;
  double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
  double l = std::sqrt(nx * nx + ny * ny + nz * nz);
  if (!(l > 0) || !std::isfinite(l)) return {0, 0, 0};
  return {nx / l, ny / l, nz / l};
}

TriMesh read_stl_binary(const std::string& path, const std::vector<std::uint8_t>& b) {
  if (b.size() < 84)
    fail(path, "truncated file (binary STL needs an 84-byte header, file has " + std::to_string(b.size()) + " bytes)");
  std::uint64_t n = load_as<std::uint32_t>(&b[80], false);
  std::uint64_t want = 84 + 50 * n;
  if (b.size() < want)
    fail(path, "truncated file (binary STL header declares " + std::to_string(n) + " facets = " + std::to_string(want) +
                   " bytes, file has " + std::to_string(b.size()) + ")");
  if (b.size() > want)
    fail(path, "not an STL file: " + std::to_string(b.size()) + " bytes, but a binary STL declaring " +
                   std::to_string(n) + " facets has " + std::to_string(want) + " and the file does not start with 'solid'");
  TriMesh m;
  m.tri.resize(3 * n);
  VertexWelder weld(m.points, std::size_t(n) / 2 + 3);
  for (std::uint64_t f = 0; f < n; ++f) {
    const std::uint8_t* q = &b[84 + 50 * f + 12];
    for (int j = 0; j < 3; ++j) {
      float c[3];
      for (int d = 0; d < 3; ++d) c[d] = load_as<float>(q + 12 * j + 4 * d, false);
      if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2]))
        fail(path, "facet " + std::to_string(f + 1) + ": non-finite vertex coordinate");
      m.tri[3 * f + j] = weld.insert(c[0], c[1], c[2]);
    }
  }
  return m;
}

// ASCII STL keywords are matched case-insensitively ("SOLID", "Facet" occur in the wild).
bool is_kw(std::string_view t, std::string_view kw) {
  if (t.size() != kw.size()) return false;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (char(std::tolower((unsigned char)t[i])) != kw[i]) return false;
  return true;
}

void expect_kw(TextCursor& in, std::string_view kw) {
  auto t = in.next_token();
  if (!is_kw(t, kw))
    fail(in.path(), "line " + std::to_string(in.line()) + ": expected '" + std::string(kw) + "', found '" +
                        std::string(t.empty() ? "end of file" : t.substr(0, 40)) + "'");
}

TriMesh read_stl_ascii(const std::string& path, const std::vector<std::uint8_t>& b) {
  std::string_view text(reinterpret_cast<const char*>(b.data()), b.size());
  TextCursor in(path, text);
  expect_kw(in, "solid");
  in.skip_line();  // the solid's name
  TriMesh m;
  VertexWelder weld(m.points, b.size() / 250 + 16);
  std::size_t f = 0;
  for (;;) {
    auto t = in.next_token();
    if (t.empty()) fail(path, "truncated file (ASCII STL without 'endsolid')");
    if (is_kw(t, "endsolid")) {
      // several solids may follow one another; their facets form one mesh
      in.skip_line();
      auto next = in.next_token();
      if (next.empty()) break;
      if (!is_kw(next, "solid"))
        fail(path, "line " + std::to_string(in.line()) + ": expected 'solid' after 'endsolid', found '" +
                       std::string(next.substr(0, 40)) + "'");
      in.skip_line();
      continue;
    }
    if (!is_kw(t, "facet"))
      fail(path, "line " + std::to_string(in.line()) + ": expected 'facet' or 'endsolid', found '" +
                     std::string(t.substr(0, 40)) + "'");
    ++f;
    expect_kw(in, "normal");
    for (int d = 0; d < 3; ++d) in.real("facet normal");
    expect_kw(in, "outer");
    expect_kw(in, "loop");
    for (int j = 0; j < 3; ++j) {
      expect_kw(in, "vertex");
      double x = in.real("vertex x"), y = in.real("vertex y"), z = in.real("vertex z");
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        fail(path, "facet " + std::to_string(f) + " (line " + std::to_string(in.line()) + "): non-finite vertex coordinate");
      m.tri.push_back(weld.insert(x, y, z));
    }
    auto e = in.token("'endloop'");
    if (is_kw(e, "vertex"))
      fail(path, "facet " + std::to_string(f) + " (line " + std::to_string(in.line()) +
                     "): more than 3 vertices (unsupported variant: polygonal facets)");
    if (!is_kw(e, "endloop"))
      fail(path, "line " + std::to_string(in.line()) + ": expected 'endloop', found '" + std::string(e.substr(0, 40)) + "'");
    expect_kw(in, "endfacet");
  }
  return m;
}

bool all_printable(const std::vector<std::uint8_t>& b) {
  for (std::uint8_t c : b)
    if (!(c >= 32 && c < 127) && c != '\n' && c != '\r' && c != '\t') return false;
  return true;
}

}  // namespace

TriMesh read_stl(const std::string& path) {
  std::vector<std::uint8_t> b = read_file_bytes(path);
  std::size_t i = 0;
  while (i < b.size() && (b[i] == ' ' || b[i] == '\t' || b[i] == '\r' || b[i] == '\n')) ++i;
  const bool solid = b.size() - i >= 5 && is_kw(std::string_view(reinterpret_cast<const char*>(&b[i]), 5), "solid");
  bool binary_size = false;
  if (b.size() >= 84) binary_size = b.size() == 84 + 50 * std::uint64_t(load_as<std::uint32_t>(&b[80], false));
  if (binary_size && !(solid && all_printable(b))) return read_stl_binary(path, b);
  if (solid) return read_stl_ascii(path, b);
  if (b.empty()) fail(path, "truncated file (empty)");
  return read_stl_binary(path, b);
}

void write_stl(const std::string& path, const TriMesh& m, bool binary) {
  const std::size_t nf = m.num_faces();
  AtomicFile f(path);
  OutBuffer o(f);
  if (binary) {
    if (nf > 0xffffffffull) fail(path, "cannot write: binary STL holds at most 2^32 - 1 facets");
    std::uint8_t head[84] = {};
    const char* title = "binary STL written by vseg (float32 coordinates)";
    std::memcpy(head, title, std::strlen(title));
    store_as<std::uint32_t>(head + 80, std::uint32_t(nf), false);
    o.raw(head, 84);
    std::uint8_t rec[50];
    for (std::size_t t = 0; t < nf; ++t) {
      Vec3 c[3];
      for (int j = 0; j < 3; ++j) c[j] = m.points[m.tri[3 * t + j]];
      // the normal of the float-rounded facet, so it matches what readers see
      Vec3 cf[3];
      for (int j = 0; j < 3; ++j) cf[j] = {double(float(c[j].x)), double(float(c[j].y)), double(float(c[j].z))};
      Vec3 n = unit_normal(cf[0], cf[1], cf[2]);
      const double vals[12] = {n.x, n.y, n.z, c[0].x, c[0].y, c[0].z, c[1].x, c[1].y, c[1].z, c[2].x, c[2].y, c[2].z};
      for (int k = 0; k < 12; ++k) {
        float v = float(vals[k]);
        if (!std::isfinite(v))
          fail(path, "cannot write: triangle " + std::to_string(t) + " has a coordinate outside the float32 range");
        store_as<float>(rec + 4 * k, v, false);
      }
      rec[48] = rec[49] = 0;
      o.raw(rec, 50);
    }
  } else {
    o.put("solid vseg\n");
    for (std::size_t t = 0; t < nf; ++t) {
      Vec3 c[3];
      for (int j = 0; j < 3; ++j) c[j] = m.points[m.tri[3 * t + j]];
      Vec3 n = unit_normal(c[0], c[1], c[2]);
      o.put("facet normal "), o.num(n.x), o.put(' '), o.num(n.y), o.put(' '), o.num(n.z);
      o.put("\n outer loop\n");
      for (int j = 0; j < 3; ++j) {
        o.put("  vertex "), o.num(c[j].x), o.put(' '), o.num(c[j].y), o.put(' '), o.num(c[j].z), o.put('\n');
      }
      o.put(" endloop\nendfacet\n");
    }
    o.put("endsolid vseg\n");
  }
  o.commit();
}

}  // namespace vseg::meshio
