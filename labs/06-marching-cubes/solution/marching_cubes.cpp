// Lab 06, reference solution: the case table derived from face segments, and a plain
// cube-by-cube extraction with a hash map of edge vertices.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"

namespace lab06 {
namespace {

struct P3 {
  double x, y, z;
};
P3 corner_pos(int c) { return {double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)}; }
P3 sub(P3 a, P3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
P3 cross(P3 a, P3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double dot(P3 a, P3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

int edge_of(int a, int b) {
  for (int e = 0; e < 12; ++e)
    if ((kEdgeCorners[e][0] == a && kEdgeCorners[e][1] == b) || (kEdgeCorners[e][0] == b && kEdgeCorners[e][1] == a)) return e;
  throw std::logic_error("edge_of: not a cube edge");
}

// The 6 faces, corners counter-clockwise seen from outside.
std::array<std::array<int, 4>, 6> faces_ccw() {
  std::array<std::array<int, 4>, 6> f;
  int n = 0;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      // the 4 corners with bit `axis` == side, in a cycle around the face
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      auto c = [&](int bu, int bv) { return (side << axis) | (bu << u) | (bv << v); };
      std::array<int, 4> cyc = {c(0, 0), c(1, 0), c(1, 1), c(0, 1)};
      P3 normal{0, 0, 0};
      (axis == 0 ? normal.x : axis == 1 ? normal.y : normal.z) = side ? 1 : -1;
      const P3 p0 = corner_pos(cyc[0]), p1 = corner_pos(cyc[1]), p2 = corner_pos(cyc[2]);
      if (dot(cross(sub(p1, p0), sub(p2, p1)), normal) < 0) std::reverse(cyc.begin(), cyc.end());
      f[std::size_t(n++)] = cyc;
    }
  return f;
}

P3 edge_mid(int e) {
  const P3 a = corner_pos(kEdgeCorners[e][0]), b = corner_pos(kEdgeCorners[e][1]);
  return {0.5 * (a.x + b.x), 0.5 * (a.y + b.y), 0.5 * (a.z + b.z)};
}

}  // namespace

CaseTable build_case_table() {
  const auto faces = faces_ccw();
  CaseTable table;
  for (int cs = 0; cs < 256; ++cs) {
    auto inside = [&](int c) { return (cs >> c) & 1; };
    int next[12];  // segment from edge e to next[e]
    std::fill(next, next + 12, -1);
    for (const auto& f : faces) {
      // walk the face boundary; record entering (out -> in) and leaving (in -> out) crossings
      int start = -1;
      for (int s = 0; s < 4; ++s)
        if (!inside(f[std::size_t(s)])) start = s;
      if (start < 0) continue;  // all inside: no crossing
      int enter = -1;
      for (int s = 1; s <= 4; ++s) {
        const int a = f[std::size_t((start + s - 1) % 4)], b = f[std::size_t((start + s) % 4)];
        if (!inside(a) && inside(b)) enter = edge_of(a, b);
        if (inside(a) && !inside(b)) next[enter] = edge_of(a, b);
      }
    }
    bool used[12] = {};
    for (int e = 0; e < 12; ++e) {
      if (next[e] < 0 || used[e]) continue;
      std::vector<int> loop;
      for (int x = e; !used[x]; x = next[x]) {
        used[x] = true;
        loop.push_back(x);
      }
      for (std::size_t i = 1; i + 1 < loop.size(); ++i)
        table.triangles[std::size_t(cs)].push_back({std::uint8_t(loop[0]), std::uint8_t(loop[i]), std::uint8_t(loop[i + 1])});
    }
  }
  // orientation: with corner 0 alone inside, the normal must point away from it
  const auto& t = table.triangles[1].at(0);
  const P3 a = edge_mid(t[0]), b = edge_mid(t[1]), c = edge_mid(t[2]);
  if (dot(cross(sub(b, a), sub(c, a)), P3{1, 1, 1}) < 0)
    for (auto& list : table.triangles)
      for (auto& tri : list) std::swap(tri[1], tri[2]);
  return table;
}

vseg::TriMesh marching_cubes_table(const vseg::Volume<float>& vol, float iso, const CaseTable& table) {
  vseg::TriMesh mesh;
  const std::int64_t nx = vol.nx(), ny = vol.ny(), nz = vol.nz();
  auto in = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return vol(i, j, k) > iso; };
  std::unordered_map<std::uint64_t, std::uint32_t> vertex_of;  // 3 * grid point + axis
  auto vertex = [&](std::int64_t i, std::int64_t j, std::int64_t k, int e) {
    const int c0 = kEdgeCorners[e][0], c1 = kEdgeCorners[e][1];
    const std::int64_t i0 = i + (c0 & 1), j0 = j + ((c0 >> 1) & 1), k0 = k + ((c0 >> 2) & 1);
    const std::int64_t i1 = i + (c1 & 1), j1 = j + ((c1 >> 1) & 1), k1 = k + ((c1 >> 2) & 1);
    const int axis = e / 4;
    const std::uint64_t key = 3 * std::uint64_t(vol.index(i0, j0, k0)) + std::uint64_t(axis);
    auto [it, fresh] = vertex_of.try_emplace(key, std::uint32_t(mesh.points.size()));
    if (fresh) {
      const float a = vol(i0, j0, k0), b = vol(i1, j1, k1);
      double t = double(iso - a) / double(b - a);
      if (!(t >= 1e-3)) t = 1e-3;
      if (t > 1 - 1e-3) t = 1 - 1e-3;
      mesh.points.push_back(vol.index_to_world(
          {double(i0) + t * double(i1 - i0), double(j0) + t * double(j1 - j0), double(k0) + t * double(k1 - k0)}));
    }
    return it->second;
  };
  for (std::int64_t k = 0; k + 1 < nz; ++k)
    for (std::int64_t j = 0; j + 1 < ny; ++j)
      for (std::int64_t i = 0; i + 1 < nx; ++i) {
        int cs = 0;
        for (int c = 0; c < 8; ++c)
          if (in(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))) cs |= 1 << c;
        for (const auto& t : table.triangles[std::size_t(cs)])
          for (int v = 0; v < 3; ++v) mesh.tri.push_back(vertex(i, j, k, t[std::size_t(v)]));
      }
  return mesh;
}

vseg::TriMesh marching_cubes_table_closed(const vseg::Volume<float>& vol, float iso, const CaseTable& table) {
  vseg::Volume<float> padded;
  static_cast<vseg::Grid&>(padded) = vol.grid();
  padded.dims = {vol.nx() + 2, vol.ny() + 2, vol.nz() + 2};
  padded.origin = vol.index_to_world({-1, -1, -1});
  padded.data.assign(padded.num_voxels(), std::numeric_limits<float>::lowest());
  for (std::int64_t k = 0; k < vol.nz(); ++k)
    for (std::int64_t j = 0; j < vol.ny(); ++j)
      for (std::int64_t i = 0; i < vol.nx(); ++i) padded(i + 1, j + 1, k + 1) = vol(i, j, k);
  return marching_cubes_table(padded, iso, table);
}

}  // namespace lab06
