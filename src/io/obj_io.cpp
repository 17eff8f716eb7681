// Wavefront OBJ (geometry subset).
//
// Written: "v x y z" per point (shortest round-trip text, double-exact), "f a b c" per
// triangle with 1-based indices. face_label is not stored.
// Read, line by line ('#' starts a comment, a trailing '\' continues a line):
//   v x y z [w | r g b]   extra values are ignored;
//   f a b c ...           each corner "v", "v/vt", "v//vn" or "v/vt/vn"; only v is used;
//                         negative v counts back from the last vertex defined so far
//                         (-1 = the latest); a polygon is fan-triangulated (v0 vi vi+1);
//   vt vn vp g o s usemtl mtllib l p and other statements are ignored.
// Errors name the line: malformed numbers, non-finite coordinates, index 0 or out of range.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "io/mesh_io_detail.hpp"

namespace vseg::meshio {

TriMesh read_obj(const std::string& path) {
  std::string text = read_file_text(path);
  TextCursor in(path, text);
  TriMesh m;
  std::vector<std::string_view> tok;
  std::vector<std::uint32_t> poly;
  std::string joined;  // a line assembled from '\' continuations
  std::string_view line;
  std::size_t nface = 0;
  while (in.next_line(line)) {
    std::size_t line_no = in.line();
    if (!line.empty() && line.back() == '\\') {
      joined.assign(line.substr(0, line.size() - 1));
      std::string_view more;
      while (in.next_line(more)) {
        bool cont = !more.empty() && more.back() == '\\';
        joined += ' ';
        joined.append(more.substr(0, more.size() - (cont ? 1 : 0)));
        if (!cont) break;
      }
      line = joined;
    }
    std::size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    split_tokens(line, tok);
    if (tok.empty()) continue;
    auto where = [&] { return "line " + std::to_string(line_no) + ": "; };
    if (tok[0] == "v") {
      if (tok.size() < 4) fail(path, where() + "vertex with fewer than 3 coordinates");
      double c[3];
      for (int d = 0; d < 3; ++d) {
        if (!TextCursor::parse_real(tok[1 + d], c[d]))
          fail(path, where() + "expected a number for a vertex coordinate, found '" + std::string(tok[1 + d].substr(0, 40)) + "'");
        if (!std::isfinite(c[d])) fail(path, where() + "non-finite vertex coordinate");
      }
      if (m.points.size() >= 0xffffffffull) fail(path, where() + "more than 2^32 - 1 vertices");
      m.points.push_back({c[0], c[1], c[2]});
    } else if (tok[0] == "f") {
      ++nface;
      if (tok.size() < 4) fail(path, where() + "face " + std::to_string(nface) + " with fewer than 3 corners");
      poly.clear();
      const long long nv = (long long)m.points.size();
      for (std::size_t j = 1; j < tok.size(); ++j) {
        std::string_view c = tok[j];
        std::size_t slash = c.find('/');
        std::string_view vs = c.substr(0, slash);
        long long idx;
        if (!TextCursor::parse_int(vs, idx))
          fail(path, where() + "face " + std::to_string(nface) + ": malformed corner '" + std::string(c.substr(0, 40)) + "'");
        long long v = idx > 0 ? idx - 1 : nv + idx;  // negative: relative to the end
        if (idx == 0 || v < 0 || v >= nv)
          fail(path, where() + "face " + std::to_string(nface) + ": vertex index " + std::to_string(idx) +
                         " out of range (" + std::to_string(nv) + " vertices defined so far)");
        poly.push_back(std::uint32_t(v));
      }
      for (std::size_t j = 1; j + 1 < poly.size(); ++j) m.tri.insert(m.tri.end(), {poly[0], poly[j], poly[j + 1]});
    }
    // everything else (vt, vn, g, o, s, usemtl, mtllib, l, p, ...) carries no geometry we keep
  }
  if (m.points.size() == 0 && m.tri.empty()) fail(path, "no vertices or faces (not an OBJ file?)");
  return m;
}

void write_obj(const std::string& path, const TriMesh& m) {
  AtomicFile f(path);
  OutBuffer o(f);
  o.put("# written by vseg\n");
  for (std::size_t v = 0; v < m.num_points(); ++v)
    o.put("v "), o.num(m.points.x[v]), o.put(' '), o.num(m.points.y[v]), o.put(' '), o.num(m.points.z[v]), o.put('\n');
  for (std::size_t t = 0; t < m.num_faces(); ++t) {
    o.put("f "), o.num(std::uint64_t(m.tri[3 * t]) + 1), o.put(' '), o.num(std::uint64_t(m.tri[3 * t + 1]) + 1);
    o.put(' '), o.num(std::uint64_t(m.tri[3 * t + 2]) + 1), o.put('\n');
  }
  o.commit();
}

}  // namespace vseg::meshio
