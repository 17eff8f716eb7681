// OFF (Geomview Object File Format), ASCII.
//
// Written: "OFF", "#V #F 0", one "x y z" line per point (double-exact text), one
// "3 a b c" line per triangle (0-based). face_label is not stored.
// Read: header keyword OFF, COFF, NOFF, CNOFF, STOFF, STCOFF, STNOFF, STCNOFF ("ST" adds 2
// texture values, "C" 4 colour values, "N" 3 normal values per vertex, all skipped); the
// counts may follow the keyword on the same line; '#' comments anywhere; vertex values
// separated by any white space; each face "n i0 .. in-1" followed by an optional colour
// up to the end of its line; polygons fan-triangulated (i0 ij ij+1). Binary OFF and
// 4OFF / nOFF are rejected as unsupported variants.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "io/mesh_io_detail.hpp"

namespace vseg::meshio {

TriMesh read_off(const std::string& path) {
  std::string text = read_file_text(path);
  TextCursor in(path, text, '#');
  auto kw = in.next_token();
  if (kw.empty()) fail(path, "truncated file (empty)");
  std::string_view k = kw;
  int extra = 0;
  if (k.size() >= 3 && k.substr(k.size() - 3) == "OFF") {
    std::string_view pre = k.substr(0, k.size() - 3);
    if (pre.substr(0, 2) == "ST") extra += 2, pre.remove_prefix(2);
    if (!pre.empty() && pre[0] == 'C') extra += 4, pre.remove_prefix(1);
    if (!pre.empty() && pre[0] == 'N') extra += 3, pre.remove_prefix(1);
    if (!pre.empty()) fail(path, "unsupported variant: OFF header '" + std::string(kw) + "'");
  } else {
    fail(path, "not an OFF file (expected 'OFF', found '" + std::string(kw.substr(0, 40)) + "')");
  }
  {
    // "OFF BINARY" marks the binary variant
    std::size_t save = in.pos(), line = in.line();
    auto t = in.next_token();
    if (t == "BINARY") fail(path, "unsupported variant: binary OFF");
    in.seek(save, line);
  }
  std::uint64_t nv = in.count("vertex count");
  std::uint64_t nf = in.count("face count");
  in.count("edge count", ~0ull >> 1);
  in.require_room(nv, std::size_t(6 + 2 * extra), "vertices");  // "x y z\n"
  in.require_room(nf, 8, "faces");                                // "3 a b c\n"
  TriMesh m;
  m.points.resize(nv);
  for (std::uint64_t v = 0; v < nv; ++v) {
    double c[3];
    for (int d = 0; d < 3; ++d) {
      c[d] = in.real("vertex coordinate");
      if (!std::isfinite(c[d]))
        fail(path, "vertex " + std::to_string(v + 1) + " (line " + std::to_string(in.line()) + "): non-finite coordinate");
    }
    for (int e = 0; e < extra; ++e) in.real("vertex attribute");
    m.points.set(v, {c[0], c[1], c[2]});
  }
  m.tri.reserve(3 * nf);
  std::vector<std::uint32_t> poly;
  for (std::uint64_t f = 0; f < nf; ++f) {
    std::uint64_t n = in.count("face vertex count", 1u << 24);
    if (n < 3) fail(path, "face " + std::to_string(f + 1) + " (line " + std::to_string(in.line()) + ") has " +
                              std::to_string(n) + " vertices (at least 3 needed)");
    poly.clear();
    for (std::uint64_t j = 0; j < n; ++j) poly.push_back(checked_index(path, in.integer("face vertex index"), 0, nv, "face", f + 1));
    for (std::size_t j = 1; j + 1 < poly.size(); ++j) m.tri.insert(m.tri.end(), {poly[0], poly[j], poly[j + 1]});
    // an optional colour follows on the same line
    std::size_t p = in.pos();
    std::string_view s = in.text();
    while (p < s.size() && s[p] != '\n') ++p;
    in.seek(p, in.line());
  }
  return m;
}

void write_off(const std::string& path, const TriMesh& m) {
  AtomicFile f(path);
  OutBuffer o(f);
  o.put("OFF\n");
  o.num(std::uint64_t(m.num_points())), o.put(' '), o.num(std::uint64_t(m.num_faces())), o.put(" 0\n");
  for (std::size_t v = 0; v < m.num_points(); ++v)
    o.num(m.points.x[v]), o.put(' '), o.num(m.points.y[v]), o.put(' '), o.num(m.points.z[v]), o.put('\n');
  for (std::size_t t = 0; t < m.num_faces(); ++t) {
    o.put("3 "), o.num(m.tri[3 * t]), o.put(' '), o.num(m.tri[3 * t + 1]), o.put(' '), o.num(m.tri[3 * t + 2]);
    o.put('\n');
  }
  o.commit();
}

}  // namespace vseg::meshio
