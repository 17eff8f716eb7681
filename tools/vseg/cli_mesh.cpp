#include "cli_mesh.hpp"

#include <cstdio>
#include <map>

#include "core/file_util.hpp"
#include "io/mesh_io.hpp"
#include "surface/mesh_topology.hpp"

namespace vseg::cli {

bool is_mesh_path(const std::string& path) { return is_tri_mesh_path(path) || is_tet_mesh_path(path); }

AnyMesh read_any_mesh(const std::string& path) {
  AnyMesh m;
  const std::string e = file_extension(path);
  if (e == ".mesh" || e == ".msh") {
    m.tets = read_tet_mesh(path);
    if (m.tets.num_tets() > 0) {
      m.has_tets = true;
      return m;
    }
  }
  m.tris = read_tri_mesh(path);
  return m;
}

namespace {
void print_bounds(const Points& p) {
  if (p.size() == 0) return;
  Vec3 lo = p[0], hi = p[0];
  for (std::size_t i = 1; i < p.size(); ++i)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[i][a]), hi[a] = std::max(hi[a], p[i][a]);
  std::printf("bounds:      [%.6g %.6g %.6g] .. [%.6g %.6g %.6g] mm\n", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
}
template <class L>
void print_labels(const char* what, const L& labels) {
  if (labels.empty()) return;
  std::map<std::int32_t, std::size_t> count;
  for (auto l : labels) count[l]++;
  std::printf("%-12s", what);
  for (auto& [l, c] : count) std::printf(" %d:%zu", l, c);
  std::printf("\n");
}
}  // namespace

void print_mesh_info(const std::string& path, const AnyMesh& m) {
  std::printf("file:        %s\n", path.c_str());
  if (m.has_tets) {
    std::printf("points:      %zu\ntets:        %zu\n", m.tets.num_points(), m.tets.num_tets());
    print_bounds(m.tets.points);
    print_labels("regions:", m.tets.region);
    for (const auto& f : m.tets.cell_scalars) std::printf("cell field:  %s\n", f.name.c_str());
    return;
  }
  std::printf("points:      %zu\ntriangles:   %zu\n", m.tris.num_points(), m.tris.num_faces());
  print_bounds(m.tris.points);
  print_labels("face labels:", m.tris.face_label);
  TopologyReport t = analyze_topology(m.tris);
  std::printf("topology:    %s, %zu component(s), Euler %lld, %zu boundary / %zu non-manifold edges\n",
              t.closed_manifold() ? "closed 2-manifold" : "not a closed 2-manifold", t.components, t.euler,
              t.boundary_edges, t.nonmanifold_edges);
  std::printf("area:        %.6g mm^2\n", surface_area(m.tris));
  if (t.closed_manifold()) std::printf("volume:      %.6g mm^3\n", signed_volume(m.tris));
}

}  // namespace vseg::cli
