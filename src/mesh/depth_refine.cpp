// Depth refinement, step 4 of the adaptation loop (definitions in depth_refine.hpp).
#include "mesh/depth_refine.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "delaunay/predicates.hpp"

namespace vseg {

namespace {

double plane_distance(const double* a, const double* b, const double* c, const double* p) {
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(len > 0)) return 0;
  return std::fabs(n[0] * (p[0] - a[0]) + n[1] * (p[1] - a[1]) + n[2] * (p[2] - a[2])) / len;
}

// The point at index i of the concatenation (edge_points, extra).
inline void point_at(const Points& e, const Points& x, std::size_t i, double* q) {
  const Points& s = i < e.size() ? e : x;
  const std::size_t k = i < e.size() ? i : i - e.size();
  q[0] = s.x[k], q[1] = s.y[k], q[2] = s.z[k];
}

// Per point its tet (NO_TET: none finite) and depth, to the candidates: the deepest point of
// every tet, when deeper than depth_mm, in order of point index.
DepthCandidates collect(const Triangulation& tri, const Points& e, const Points& x, const std::vector<TetId>& tet,
                        const std::vector<double>& depth, double depth_mm) {
  DepthCandidates out;
  std::vector<double> best(tri.num_slots(), -1);
  std::vector<std::uint32_t> arg(tri.num_slots(), 0);
  for (std::size_t i = 0; i < tet.size(); ++i) {
    if (tet[i] == NO_TET) continue;
    ++out.located;
    out.max_depth = std::max(out.max_depth, depth[i]);
    if (depth[i] > best[tet[i]]) best[tet[i]] = depth[i], arg[tet[i]] = std::uint32_t(i);
  }
  std::vector<std::uint32_t> pick;
  for (std::size_t t = 0; t < best.size(); ++t)
    if (best[t] > depth_mm) pick.push_back(arg[t]);
  std::sort(pick.begin(), pick.end());
  for (std::uint32_t i : pick) {
    double q[3];
    point_at(e, x, i, q);
    out.points.push_back({q[0], q[1], q[2]});
  }
  return out;
}

double depth_of(const Triangulation& tri, TetId t, const double* q) {
  const VertexId* v = &tri.tet_v[4 * std::size_t(t)];
  return depth_in_tet(tri.point(v[0]), tri.point(v[1]), tri.point(v[2]), tri.point(v[3]), q);
}

}  // namespace

double depth_in_tet(const double* a, const double* b, const double* c, const double* d, const double* p) {
  return std::min({plane_distance(b, c, d, p), plane_distance(a, c, d, p), plane_distance(a, b, d, p),
                   plane_distance(a, b, c, p)});
}

DepthCandidates deep_edge_points(const Triangulation& tri, const Points& edge_points,
                                 const std::vector<Neighbor>* nearest, const Points& extra, double depth_mm,
                                 int threads) {
  const std::size_t n = edge_points.size() + extra.size();
  std::vector<TetId> tet(n, NO_TET);
  std::vector<double> depth(n, 0);
  if (nearest && nearest->size() != edge_points.size()) nearest = nullptr;
  const int nthreads = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel num_threads(nthreads)
  {
    TetId prev = NO_TET;
#pragma omp for schedule(static)
    for (std::int64_t i = 0; i < std::int64_t(n); ++i) {
      double q[3];
      point_at(edge_points, extra, std::size_t(i), q);
      TetId hint = prev;
      if (nearest && std::size_t(i) < edge_points.size()) {
        const VertexId v = VertexId((*nearest)[std::size_t(i)].id);
        if (v < tri.num_vertices() && tri.is_inserted(v)) hint = tri.vertex_tet[v];
      }
      const TetId t = tri.locate(q, hint);
      if (t == NO_TET) continue;
      prev = t;
      if (tri.is_ghost(t)) continue;
      tet[std::size_t(i)] = t;
      depth[std::size_t(i)] = depth_of(tri, t, q);
    }
  }
  return collect(tri, edge_points, extra, tet, depth, depth_mm);
}

DepthCandidates deep_edge_points_reference(const Triangulation& tri, const Points& edge_points, const Points& extra,
                                           double depth_mm) {
  const std::size_t n = edge_points.size() + extra.size();
  std::vector<TetId> tet(n, NO_TET);
  std::vector<double> depth(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    double q[3];
    point_at(edge_points, extra, i, q);
    for (TetId t = 0; t < tri.num_slots(); ++t) {
      if (!tri.is_live(t) || tri.is_ghost(t)) continue;
      const VertexId* v = &tri.tet_v[4 * std::size_t(t)];
      const double* c[4] = {tri.point(v[0]), tri.point(v[1]), tri.point(v[2]), tri.point(v[3])};
      bool inside = true;
      for (int f = 0; f < 4 && inside; ++f) {
        const double* s[4] = {c[0], c[1], c[2], c[3]};
        s[f] = q;
        inside = orient3d(s[0], s[1], s[2], s[3]) >= 0;
      }
      if (inside) {
        tet[i] = t;
        depth[i] = depth_of(tri, t, q);
        break;
      }
    }
  }
  return collect(tri, edge_points, extra, tet, depth, depth_mm);
}

}  // namespace vseg
