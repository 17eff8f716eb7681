// MEDIT / INRIA .mesh (ASCII), as read by MEDIT, MMG, CGAL and Gmsh.
//
// Written: "MeshVersionFormatted 2" (double precision), "Dimension 3", Vertices with
// reference 0, then Triangles (TriMesh, ref = face_label or 0) or Tetrahedra (TetMesh,
// ref = region or 0), 1-based indices, "End". Tets keep the mesh's orientation
// (positive volume, as MEDIT/MMG expect).
//
// Read: MeshVersionFormatted 1 or 2, Dimension 3, keywords case-insensitively, '#' comments.
// Vertices, Triangles, Quadrilaterals (split into two triangles along the 1-3 diagonal),
// Tetrahedra are used; Edges, Hexahedra, Prisms, Pyramids, Corners, Ridges, Required*,
// Normals, Tangents and their *AtVertices/*AtEdges tables are skipped; other keywords
// are an error (their record size is unknown). References become labels; when every
// reference is 0 the mesh reads back without labels.
#include <climits>
#include <cstdint>
#include <string>
#include <vector>

#include "io/mesh_io_detail.hpp"

namespace vseg::meshio {

namespace {

void write_vertices(OutBuffer& o, const Points& p) {
  o.put("MeshVersionFormatted 2\nDimension 3\n\nVertices\n");
  o.num(std::uint64_t(p.size()));
  o.put('\n');
  for (std::size_t v = 0; v < p.size(); ++v)
    o.num(p.x[v]), o.put(' '), o.num(p.y[v]), o.put(' '), o.num(p.z[v]), o.put(" 0\n");
}

void write_cells(OutBuffer& o, const char* keyword, const std::vector<std::uint32_t>& conn, int k,
                 const std::vector<std::int32_t>& ref) {
  std::size_t n = conn.size() / std::size_t(k);
  o.put("\n");
  o.put(keyword);
  o.put("\n");
  o.num(std::uint64_t(n));
  o.put('\n');
  for (std::size_t c = 0; c < n; ++c) {
    for (int j = 0; j < k; ++j) o.num(std::uint64_t(conn[std::size_t(k) * c + j]) + 1), o.put(' ');
    o.num(ref.empty() ? std::int32_t(0) : ref[c]);
    o.put('\n');
  }
}

struct MeditFile {
  Points points;
  std::vector<long long> tri, tet;  // 1-based, as read
  std::vector<std::int32_t> tri_ref, tet_ref;
  bool has_hex = false;
};

std::int32_t read_ref(TextCursor& in) {
  long long r = in.integer("reference");
  if (r < INT32_MIN || r > INT32_MAX)
    fail(in.path(), "line " + std::to_string(in.line()) + ": reference " + std::to_string(r) + " does not fit 32 bits");
  return std::int32_t(r);
}

MeditFile parse_medit(const std::string& path) {
  std::string text = read_file_text(path);
  TextCursor in(path, text, '#');
  MeditFile m;
  auto kw0 = in.next_token();
  if (lower_ascii(kw0) != "meshversionformatted")
    fail(path, "not a MEDIT .mesh file (expected 'MeshVersionFormatted', found '" +
                   std::string(kw0.empty() ? "end of file" : kw0.substr(0, 40)) + "')");
  long long version = in.integer("mesh version");
  if (version != 1 && version != 2)
    fail(path, "unsupported variant: MeshVersionFormatted " + std::to_string(version) + " (readable: 1, 2)");
  bool seen_dim = false;
  for (;;) {
    auto tok = in.next_token();
    if (tok.empty()) break;
    std::string kw = lower_ascii(tok);
    if (kw == "end") break;
    if (kw == "dimension") {
      long long d = in.integer("dimension");
      if (d != 3) fail(path, "unsupported variant: Dimension " + std::to_string(d) + " (only 3 is supported)");
      seen_dim = true;
      continue;
    }
    if (!seen_dim) fail(path, "line " + std::to_string(in.line()) + ": '" + std::string(tok) + "' before Dimension");
    // values per record of the tables we skip; 0 = a table we read
    int per = -1;
    if (kw == "vertices" || kw == "triangles" || kw == "quadrilaterals" || kw == "tetrahedra") per = 0;
    else if (kw == "edges") per = 3;
    else if (kw == "hexahedra") per = 9;
    else if (kw == "prisms") per = 7;
    else if (kw == "pyramids") per = 6;
    else if (kw == "corners" || kw == "ridges" || kw.rfind("required", 0) == 0) per = 1;
    else if (kw == "normals" || kw == "tangents") per = 3;
    else if (kw == "normalatvertices" || kw == "tangentatvertices") per = 2;
    else if (kw == "normalattrianglevertices" || kw == "tangentatedges") per = 3;
    else fail(path, "line " + std::to_string(in.line()) + ": unsupported keyword '" + std::string(tok) + "'");
    std::uint64_t n = in.count(kw);
    in.require_room(n, 2, kw);  // every record holds at least one "0 "
    if (kw == "vertices") {
      m.points.reserve(m.points.size() + n);
      for (std::uint64_t i = 0; i < n; ++i) {
        double x = in.finite_real("vertex x"), y = in.finite_real("vertex y"), z = in.finite_real("vertex z");
        m.points.push_back({x, y, z});
        in.integer("vertex reference");
      }
    } else if (kw == "triangles") {
      for (std::uint64_t i = 0; i < n; ++i) {
        for (int j = 0; j < 3; ++j) m.tri.push_back(in.integer("triangle vertex"));
        m.tri_ref.push_back(read_ref(in));
      }
    } else if (kw == "quadrilaterals") {
      for (std::uint64_t i = 0; i < n; ++i) {
        long long q[4];
        for (auto& v : q) v = in.integer("quadrilateral vertex");
        std::int32_t r = read_ref(in);
        m.tri.insert(m.tri.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
        m.tri_ref.push_back(r), m.tri_ref.push_back(r);
      }
    } else if (kw == "tetrahedra") {
      for (std::uint64_t i = 0; i < n; ++i) {
        for (int j = 0; j < 4; ++j) m.tet.push_back(in.integer("tetrahedron vertex"));
        m.tet_ref.push_back(read_ref(in));
      }
    } else {
      if (kw == "hexahedra") m.has_hex = m.has_hex || n > 0;
      for (std::uint64_t i = 0; i < n * std::uint64_t(per); ++i) in.real(kw);
    }
  }
  return m;
}

void to_cells(const std::string& path, const std::vector<long long>& raw, int k, std::size_t nv, const char* what,
              std::vector<std::uint32_t>& out) {
  out.resize(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) out[i] = checked_index(path, raw[i], 1, nv, what, i / k + 1);
}

bool all_zero(const std::vector<std::int32_t>& r) {
  for (std::int32_t v : r)
    if (v != 0) return false;
  return true;
}

}  // namespace

void write_medit(const std::string& path, const TriMesh& mesh) {
  AtomicFile f(path);
  OutBuffer o(f);
  write_vertices(o, mesh.points);
  write_cells(o, "Triangles", mesh.tri, 3, mesh.face_label);
  o.put("\nEnd\n");
  o.commit();
}

void write_medit(const std::string& path, const TetMesh& mesh) {
  AtomicFile f(path);
  OutBuffer o(f);
  write_vertices(o, mesh.points);
  write_cells(o, "Tetrahedra", mesh.tet, 4, mesh.region);
  o.put("\nEnd\n");
  o.commit();
}

TriMesh read_medit_tri(const std::string& path) {
  MeditFile m = parse_medit(path);
  if (m.tri.empty()) fail(path, "no Triangles or Quadrilaterals in the file");
  TriMesh t;
  to_cells(path, m.tri, 3, m.points.size(), "triangle", t.tri);
  t.points = std::move(m.points);
  if (!all_zero(m.tri_ref)) t.face_label = std::move(m.tri_ref);
  return t;
}

TetMesh read_medit_tet(const std::string& path) {
  MeditFile m = parse_medit(path);
  if (m.tet.empty() && !m.tri.empty()) return {};  // a surface: read_tri_mesh reads it
  if (m.tet.empty())
    fail(path, m.has_hex ? "unsupported variant: hexahedra only (no Tetrahedra)" : "no Tetrahedra in the file");
  TetMesh t;
  to_cells(path, m.tet, 4, m.points.size(), "tetrahedron", t.tet);
  t.points = std::move(m.points);
  if (!all_zero(m.tet_ref)) t.region = std::move(m.tet_ref);
  return t;
}

}  // namespace vseg::meshio
