// Small parts and spikes; see surface_filters.hpp.
#include "surface/surface_filters.hpp"

#include <algorithm>
#include <functional>
#include <cmath>
#include <numeric>
#include <vector>

#include "surface/mesh_topology.hpp"

namespace vseg {

namespace {

std::uint32_t find_root(std::vector<std::uint32_t>& p, std::uint32_t x) {
  while (p[x] != x) {
    p[x] = p[p[x]];
    x = p[x];
  }
  return x;
}

}  // namespace

PartsRemoved remove_small_parts(TriMesh& mesh, double min_volume_abs, double min_fraction) {
  PartsRemoved r;
  const std::size_t V = mesh.num_points(), F = mesh.num_faces();
  std::vector<std::uint32_t> parent(V);
  std::iota(parent.begin(), parent.end(), 0u);
  for (std::size_t f = 0; f < F; ++f)
    for (int k = 1; k < 3; ++k) {
      const std::uint32_t a = find_root(parent, mesh.tri[3 * f]), b = find_root(parent, mesh.tri[3 * f + std::size_t(k)]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::vector<double> vol(V, 0);
  std::vector<std::uint8_t> has_face(V, 0);
  for (std::size_t f = 0; f < F; ++f) {
    const std::uint32_t* t = &mesh.tri[3 * f];
    const Vec3 a = mesh.points[t[0]], b = mesh.points[t[1]], c = mesh.points[t[2]];
    const std::uint32_t root = find_root(parent, t[0]);
    vol[root] += dot(a, cross(b, c)) / 6.0;
    has_face[root] = 1;
  }
  double largest = 0;
  for (std::size_t v = 0; v < V; ++v)
    if (has_face[v] && find_root(parent, std::uint32_t(v)) == v) {
      ++r.components_before;
      largest = std::max(largest, std::abs(vol[v]));
    }
  const double min_volume = std::max(min_volume_abs, min_fraction * largest);
  std::vector<std::uint32_t> tri;
  std::vector<std::int32_t> label;
  tri.reserve(mesh.tri.size());
  for (std::size_t f = 0; f < F; ++f) {
    const std::uint32_t root = find_root(parent, mesh.tri[3 * f]);
    if (std::abs(vol[root]) < min_volume) {
      ++r.faces_removed;
      continue;
    }
    tri.insert(tri.end(), mesh.tri.begin() + std::ptrdiff_t(3 * f), mesh.tri.begin() + std::ptrdiff_t(3 * f + 3));
    if (!mesh.face_label.empty()) label.push_back(mesh.face_label[f]);
  }
  // Compact the vertices in order of first use.
  std::vector<std::uint32_t> id(V, ~0u);
  Points pts;
  for (std::uint32_t& v : tri) {
    if (id[v] == ~0u) {
      id[v] = std::uint32_t(pts.size());
      pts.push_back(mesh.points[v]);
    }
    v = id[v];
  }
  std::vector<std::uint8_t> kept(V, 0);
  for (std::size_t v = 0; v < V; ++v) kept[v] = has_face[v] && std::abs(vol[v]) >= min_volume;
  for (std::size_t v = 0; v < V; ++v)
    if (kept[v] && find_root(parent, std::uint32_t(v)) == v) {
      ++r.components_after;
      r.volumes.push_back(std::abs(vol[v]));
    }
  std::sort(r.volumes.begin(), r.volumes.end(), std::greater<>());
  mesh.points = std::move(pts);
  mesh.tri = std::move(tri);
  mesh.face_label = std::move(label);
  return r;
}

std::size_t separate_copies(TriMesh& mesh, const std::vector<std::uint32_t>& origin, double fraction) {
  const std::size_t V = mesh.num_points();
  if (origin.size() != V) return 0;
  std::vector<std::uint32_t> uses;
  {
    std::uint32_t mx = 0;
    for (std::uint32_t o : origin) mx = std::max(mx, o);
    uses.assign(std::size_t(mx) + 1, 0);
  }
  for (std::uint32_t o : origin) ++uses[o];
  const VertexAdjacency adj = vertex_adjacency(mesh);
  std::vector<std::pair<std::uint32_t, Vec3>> moves;
  for (std::uint32_t v = 0; v < V; ++v) {
    if (uses[origin[v]] < 2) continue;
    const std::uint32_t b = adj.offset[v], e = adj.offset[v + 1];
    if (b == e) continue;
    Vec3 c{0, 0, 0};
    double len = 0;
    const Vec3 p = mesh.points[v];
    for (std::uint32_t k = b; k < e; ++k) {
      const Vec3 q = mesh.points[adj.adj[k]];
      c = c + q;
      len += norm(q - p);
    }
    c = c / double(e - b);
    len /= double(e - b);
    const Vec3 d = c - p;
    const double nd = norm(d);
    if (nd > 0) moves.emplace_back(v, p + d * (std::min(fraction * len, 0.5 * nd) / nd));
  }
  for (const auto& [v, q] : moves) mesh.points.set(v, q);
  return moves.size();
}

std::vector<double> cone_angles(const TriMesh& mesh) {
  std::vector<double> ang(mesh.num_points(), 0);
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const std::uint32_t* t = &mesh.tri[3 * f];
    for (int k = 0; k < 3; ++k) {
      const Vec3 p = mesh.points[t[k]], a = mesh.points[t[(k + 1) % 3]], b = mesh.points[t[(k + 2) % 3]];
      const Vec3 u = a - p, v = b - p;
      const double nu = norm(u), nv = norm(v);
      if (nu > 0 && nv > 0) ang[t[k]] += std::acos(std::clamp(dot(u, v) / (nu * nv), -1.0, 1.0));
    }
  }
  return ang;
}

std::size_t remove_spikes(TriMesh& mesh, double max_angle_deg, int passes) {
  if (!(max_angle_deg > 0)) return 0;
  const double limit = max_angle_deg * M_PI / 180.0;
  const VertexAdjacency adj = vertex_adjacency(mesh);
  std::size_t moved = 0;
  for (int pass = 0; pass < passes; ++pass) {
    const std::vector<double> ang = cone_angles(mesh);
    std::vector<std::pair<std::uint32_t, Vec3>> moves;
    for (std::uint32_t v = 0; v < mesh.num_points(); ++v) {
      const std::uint32_t b = adj.offset[v], e = adj.offset[v + 1];
      if (b == e || !(ang[v] < limit)) continue;
      Vec3 c{0, 0, 0};
      for (std::uint32_t k = b; k < e; ++k) c = c + mesh.points[adj.adj[k]];
      moves.emplace_back(v, c / double(e - b));
    }
    if (moves.empty()) break;
    for (const auto& [v, p] : moves) mesh.points.set(v, p);
    moved += moves.size();
  }
  return moved;
}

}  // namespace vseg
