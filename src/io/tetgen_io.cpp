// TetGen .node / .ele output (write only), readable by `tetgen -r` and Triangle-style tools.
//
//   BASE.node: "<#points> 3 0 0", then "<i> <x> <y> <z>" per point;
//   BASE.ele:  "<#tets> 4 <1 if regions else 0>", then "<i> <n0> <n1> <n2> <n3> [region]".
// Indices are 1-based (TetGen's default; it detects the base from the first point's index,
// and the .ele must use the same base). The region label is the tet's region attribute.
// Node order: the mesh's own, which is TetGen's: `tetgen -r` reading our files writes
// every tet back with the same corners in the same order (checked in test_io_mesh), i.e.
// det(p1 - p0, p2 - p0, p3 - p0) > 0 in both conventions.
// Both files are committed only after both were written completely.
#include <string>

#include "io/mesh_io_detail.hpp"

namespace vseg::meshio {

void write_tetgen(const std::string& path, const TetMesh& mesh) {
  std::string ext = file_extension(path);
  std::string base = path.substr(0, path.size() - ext.size());
  const Points& p = mesh.points;
  const std::size_t nt = mesh.num_tets();
  AtomicFile fn(base + ".node"), fe(base + ".ele");
  OutBuffer on(fn), oe(fe);
  on.num(std::uint64_t(p.size()));
  on.put(" 3 0 0\n");
  for (std::size_t v = 0; v < p.size(); ++v) {
    on.num(std::uint64_t(v + 1)), on.put(' ');
    on.num(p.x[v]), on.put(' '), on.num(p.y[v]), on.put(' '), on.num(p.z[v]), on.put('\n');
  }
  const bool regions = !mesh.region.empty();
  oe.num(std::uint64_t(nt));
  oe.put(regions ? " 4 1\n" : " 4 0\n");
  for (std::size_t t = 0; t < nt; ++t) {
    const std::uint32_t* q = &mesh.tet[4 * t];
    oe.num(std::uint64_t(t + 1));
    for (int j = 0; j < 4; ++j) oe.put(' '), oe.num(std::uint64_t(q[j]) + 1);
    if (regions) oe.put(' '), oe.num(mesh.region[t]);
    oe.put('\n');
  }
  on.flush();
  oe.flush();
  fn.commit();
  fe.commit();
}

}  // namespace vseg::meshio
