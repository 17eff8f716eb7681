// Plain point lists (.xyz): one point a line, "x y z" separated by white space.
//
// Read: blank lines and lines whose first non-blank character is '#' are skipped; a '#'
// after the numbers starts a trailing comment; columns after the third (normals,
// intensities) are ignored. A line with fewer than 3 numbers, a malformed or a non-finite
// number is an error naming the line.
// Written: "x y z" in shortest round-trip form (parses back to the identical doubles, like
// "%.17g" but without redundant digits).
#include <cmath>
#include <string>
#include <vector>

#include "io/mesh_io.hpp"
#include "io/mesh_io_detail.hpp"

namespace vseg {

Points read_points_xyz(const std::string& path) {
  std::string text = read_file_text(path);
  meshio::TextCursor in(path, text);
  Points p;
  p.reserve(text.size() / 40);
  std::vector<std::string_view> tok;
  std::string_view line;
  while (in.next_line(line)) {
    std::size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    meshio::split_tokens(line, tok);
    if (tok.empty()) continue;
    auto where = "line " + std::to_string(in.line()) + ": ";
    if (tok.size() < 3)
      fail(path, where + "expected 3 numbers (x y z), found " + std::to_string(tok.size()));
    double c[3];
    for (int d = 0; d < 3; ++d) {
      if (!meshio::TextCursor::parse_real(tok[d], c[d]))
        fail(path, where + "expected a number, found '" + std::string(tok[d].substr(0, 40)) + "'");
      if (!std::isfinite(c[d])) fail(path, where + "non-finite coordinate");
    }
    p.push_back({c[0], c[1], c[2]});
  }
  return p;
}

void write_points_xyz(const std::string& path, const Points& points) {
  if (points.y.size() != points.x.size() || points.z.size() != points.x.size())
    fail(path, "cannot write: point arrays x, y, z differ in length");
  AtomicFile f(path);
  meshio::OutBuffer o(f);
  for (std::size_t v = 0; v < points.size(); ++v) {
    if (!std::isfinite(points.x[v]) || !std::isfinite(points.y[v]) || !std::isfinite(points.z[v]))
      fail(path, "cannot write: point " + std::to_string(v) + " has a non-finite coordinate");
    o.num(points.x[v]), o.put(' '), o.num(points.y[v]), o.put(' '), o.num(points.z[v]), o.put('\n');
  }
  o.commit();
}

}  // namespace vseg
