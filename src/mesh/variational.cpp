// Variational targets (eq. 4.4, boundary attraction) and boundary refinement candidates;
// see variational.hpp.
#include "mesh/variational.hpp"

#include <omp.h>

#include <cmath>

#include "core/error.hpp"

namespace vseg {

namespace {

int thread_count(int threads) { return threads > 0 ? threads : omp_get_max_threads(); }

Vec3 vertex_of(const Triangulation& tri, VertexId v) {
  const double* p = tri.point(v);
  return {p[0], p[1], p[2]};
}

}  // namespace

Points inserted_points(const Triangulation& tri, std::vector<VertexId>& ids) {
  Points pts;
  ids.clear();
  for (VertexId v = 0; v < tri.num_vertices(); ++v)
    if (tri.is_inserted(v)) {
      pts.push_back(vertex_of(tri, v));
      ids.push_back(v);
    }
  return pts;
}

std::vector<std::uint8_t> hull_vertices(const Triangulation& tri) {
  std::vector<std::uint8_t> hull(tri.num_vertices(), 0);
  for (TetId t = 0; t < tri.num_slots(); ++t)
    if (tri.is_live(t) && tri.is_ghost(t))
      for (int k = 0; k < 3; ++k) hull[tri.tet_v[4 * std::size_t(t) + k]] = 1;
  return hull;
}

std::vector<double> odt_targets(const Triangulation& tri, const SizingSampler& h, int threads) {
  const std::size_t nv = tri.num_vertices(), ns = tri.num_slots();
  // Per slot: w = |T| / h^3(G) and w c = (|T| p0 + N / 12) / h^3(G) (header); 0 for free
  // and ghost slots.
  std::vector<double> w(ns, 0), wc(3 * ns, 0);
#pragma omp parallel for schedule(static) num_threads(thread_count(threads))
  for (std::size_t t = 0; t < ns; ++t) {
    if (!tri.is_live(TetId(t)) || tri.is_ghost(TetId(t))) continue;
    const VertexId* tv = &tri.tet_v[4 * t];
    const Vec3 p0 = vertex_of(tri, tv[0]), p1 = vertex_of(tri, tv[1]), p2 = vertex_of(tri, tv[2]),
               p3 = vertex_of(tri, tv[3]);
    const Vec3 d1 = p1 - p0, d2 = p2 - p0, d3 = p3 - p0;
    const Vec3 c23 = cross(d2, d3), c31 = cross(d3, d1), c12 = cross(d1, d2);
    const double vol = dot(d1, c23) / 6;
    const Vec3 N = norm2(d1) * c23 + norm2(d2) * c31 + norm2(d3) * c12;
    const double hg = h(0.25 * (((p0 + p1) + p2) + p3));
    const double inv_h3 = 1.0 / (hg * hg * hg);
    const Vec3 m = (vol * p0 + N / 12) * inv_h3;
    w[t] = vol * inv_h3;
    wc[3 * t] = m.x;
    wc[3 * t + 1] = m.y;
    wc[3 * t + 2] = m.z;
  }
  // Scatter to the corners in slot order (deterministic sums).
  std::vector<double> sw(nv, 0), swc(3 * nv, 0);
  for (std::size_t t = 0; t < ns; ++t) {
    if (w[t] == 0) continue;
    for (int k = 0; k < 4; ++k) {
      const std::size_t v = tri.tet_v[4 * t + std::size_t(k)];
      sw[v] += w[t];
      for (int a = 0; a < 3; ++a) swc[3 * v + std::size_t(a)] += wc[3 * t + std::size_t(a)];
    }
  }
  const std::vector<std::uint8_t> hull = hull_vertices(tri);
  std::vector<double> target(tri.xyz.begin(), tri.xyz.end());
  for (std::size_t v = 0; v < nv; ++v) {
    if (!tri.is_inserted(VertexId(v)) || hull[v] || !(sw[v] > 0)) continue;
    for (int a = 0; a < 3; ++a) target[3 * v + std::size_t(a)] = swc[3 * v + std::size_t(a)] / sw[v];
  }
  return target;
}

Vec3 Attraction::target(std::size_t j, Vec3 fallback) const {
  if (!(sum_w[j] > 0)) return fallback;
  return Vec3{sum_wx[3 * j], sum_wx[3 * j + 1], sum_wx[3 * j + 2]} / sum_w[j];
}

Attraction attraction_sums(const KdTree& vertices, const Points& edge_points, const Points& corners,
                           const AttractionParams& params, int threads, const std::vector<Neighbor>* edge_nearest) {
  if (!(params.corner_weight >= 0)) throw Error("variational: corner_weight must be >= 0");
  const std::size_t n = vertices.size();
  Attraction acc;
  acc.sum_w.assign(n, 0);
  acc.sum_wx.assign(3 * n, 0);
  acc.count.assign(n, 0);
  if (n == 0) return acc;
  if (edge_nearest && edge_nearest->size() != edge_points.size())
    throw Error("variational: the edge points' nearest vertices do not match the edge points");
  std::vector<Neighbor> own;
  auto accumulate = [&](const Points& pts, double weight, const std::vector<Neighbor>* given) {
    if (!given) {
      own.resize(pts.size());
      vertices.nearest_batch(pts.x.data(), pts.y.data(), pts.z.data(), pts.size(), own.data(), nullptr,
                             thread_count(threads));
    }
    const std::vector<Neighbor>& nearest = given ? *given : own;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const std::size_t j = nearest[i].id;
      const double wd = weight * std::sqrt(nearest[i].d2);
      acc.sum_w[j] += wd;
      acc.sum_wx[3 * j] += wd * pts.x[i];
      acc.sum_wx[3 * j + 1] += wd * pts.y[i];
      acc.sum_wx[3 * j + 2] += wd * pts.z[i];
      ++acc.count[j];
    }
  };
  accumulate(edge_points, 1.0, edge_nearest);
  accumulate(corners, params.corner_weight, nullptr);
  return acc;
}

namespace {
// attraction_sums without corners, the edge points' nearest vertices given (ids = indices
// of the n vertices): the same sums in the same order.
Attraction attraction_sums_given(std::size_t n, const Points& edge_points, const std::vector<Neighbor>& nearest) {
  Attraction acc;
  acc.sum_w.assign(n, 0);
  acc.sum_wx.assign(3 * n, 0);
  acc.count.assign(n, 0);
  if (n == 0) return acc;
  for (std::size_t i = 0; i < edge_points.size(); ++i) {
    const std::size_t j = nearest[i].id;
    const double wd = 1.0 * std::sqrt(nearest[i].d2);
    acc.sum_w[j] += wd;
    acc.sum_wx[3 * j] += wd * edge_points.x[i];
    acc.sum_wx[3 * j + 1] += wd * edge_points.y[i];
    acc.sum_wx[3 * j + 2] += wd * edge_points.z[i];
    ++acc.count[j];
  }
  return acc;
}
}  // namespace

std::vector<Vec3> surface_attraction_targets(const Points& pts, const Points& edge_points,
                                             const std::vector<Neighbor>& nearest, const SurfaceAttraction& sa,
                                             int threads, std::vector<std::uint32_t>& edge_count) {
  if (!sa.on()) throw Error("variational: the surface attraction needs normals, an edge tree and a slab > 0");
  if (nearest.size() != edge_points.size() || sa.normals->size() != edge_points.size())
    throw Error("variational: the edge points, their normals and their nearest vertices do not match");
  const std::size_t n = pts.size();
  edge_count.assign(n, 0);
  for (const Neighbor& nb : nearest) ++edge_count[nb.id];
  // E, the nearest edge point of every vertex with points.
  std::vector<PointId> own(n, PointId(0));
  const std::int64_t sn = std::int64_t(n);
#pragma omp parallel for schedule(dynamic, 256) num_threads(thread_count(threads))
  for (std::int64_t j = 0; j < sn; ++j)
    if (edge_count[std::size_t(j)] > 0) own[std::size_t(j)] = sa.edge_tree->nearest(pts[std::size_t(j)]).id;
  std::vector<double> sum(3 * n, 0);
  std::vector<std::uint32_t> counted(n, 0);
  for (std::size_t i = 0; i < edge_points.size(); ++i) {
    const std::size_t j = nearest[i].id;
    const PointId e = own[j];
    const Vec3 ne = (*sa.normals)[e], vi = edge_points[i];
    if (std::fabs(dot(vi - edge_points[e], ne)) > sa.slab_mm || dot((*sa.normals)[i], ne) < sa.min_cos) continue;
    sum[3 * j] += vi.x, sum[3 * j + 1] += vi.y, sum[3 * j + 2] += vi.z;
    ++counted[j];
  }
  std::vector<Vec3> out(n);
  for (std::size_t j = 0; j < n; ++j) {
    out[j] = pts[j];
    if (edge_count[j] == 0) continue;
    const Vec3 e = edge_points[own[j]], ne = (*sa.normals)[own[j]];
    const Vec3 c = counted[j] ? Vec3{sum[3 * j], sum[3 * j + 1], sum[3 * j + 2]} / double(counted[j]) : pts[j];
    out[j] = c - dot(c - e, ne) * ne;
  }
  return out;
}

VariationalTargets variational_targets(const Triangulation& tri, const SizingSampler& h, const Points& edge_points,
                                       const Points& corners, const AttractionParams& params, int threads,
                                       const std::vector<Neighbor>* edge_nearest) {
  VariationalTargets out;
  out.xyz = odt_targets(tri, h, threads);
  const std::size_t nv = tri.num_vertices();
  const std::vector<std::uint8_t> hull = hull_vertices(tri);
  out.role.assign(nv, VertexRole::absent);
  for (std::size_t v = 0; v < nv; ++v)
    if (tri.is_inserted(VertexId(v))) out.role[v] = hull[v] ? VertexRole::hull : VertexRole::interior;
  std::vector<VertexId> ids;
  const Points pts = inserted_points(tri, ids);
  // With the edge points' nearest vertices given (VertexIds), the tree serves the corners
  // only: it is built over the vertices when there are corners (ids = indices into pts).
  std::vector<Neighbor> given;
  if (edge_nearest) {
    if (edge_nearest->size() != edge_points.size())
      throw Error("variational: the edge points' nearest vertices do not match the edge points");
    std::vector<std::uint32_t> index_of(tri.num_vertices(), ~std::uint32_t(0));
    for (std::size_t j = 0; j < ids.size(); ++j) index_of[ids[j]] = std::uint32_t(j);
    given.resize(edge_nearest->size());
    for (std::size_t i = 0; i < given.size(); ++i) {
      const Neighbor& nb = (*edge_nearest)[i];
      if (nb.id >= tri.num_vertices() || index_of[nb.id] == ~std::uint32_t(0))
        throw Error("variational: an edge point's nearest vertex is not inserted");
      given[i] = {PointId(index_of[nb.id]), nb.d2};
    }
  }
  const KdTree tree = edge_nearest && corners.size() == 0 ? KdTree() : KdTree(pts);
  // The surface attraction needs the edge points' nearest vertices too: queried once here
  // when the caller did not give them, and handed to attraction_sums as given.
  const bool surface_on = params.surface.on() && pts.size() > 0 && edge_points.size() > 0;
  bool have_given = edge_nearest != nullptr;
  if (surface_on && !have_given) {
    given.resize(edge_points.size());
    tree.nearest_batch(edge_points.x.data(), edge_points.y.data(), edge_points.z.data(), edge_points.size(),
                       given.data(), nullptr, thread_count(threads));
    have_given = true;
  }
  const Attraction acc = edge_nearest && corners.size() == 0
                             ? attraction_sums_given(pts.size(), edge_points, given)
                             : attraction_sums(tree, edge_points, corners, params, threads, have_given ? &given : nullptr);
  // The surface attraction for the vertices without corner points.
  std::vector<Vec3> surface;
  std::vector<std::uint32_t> edge_count;
  if (surface_on) surface = surface_attraction_targets(pts, edge_points, given, params.surface, threads, edge_count);
  for (std::size_t j = 0; j < ids.size(); ++j) {
    const VertexId v = ids[j];
    if (hull[v] || acc.count[j] == 0) continue;
    out.role[v] = VertexRole::boundary;
    const bool by_surface = !surface.empty() && edge_count[j] == acc.count[j];
    const Vec3 x = by_surface ? surface[j] : acc.target(j, pts[j]);
    out.xyz[3 * std::size_t(v)] = x.x;
    out.xyz[3 * std::size_t(v) + 1] = x.y;
    out.xyz[3 * std::size_t(v) + 2] = x.z;
  }
  return out;
}

void moved_vertices(const Triangulation& tri, const VariationalTargets& targets, std::vector<VertexId>& ids,
                    std::vector<double>& new_xyz) {
  if (targets.xyz.size() != tri.xyz.size()) throw Error("variational: targets do not match the triangulation");
  ids.clear();
  new_xyz.clear();
  for (std::size_t v = 0; v < tri.num_vertices(); ++v) {
    const double* t = &targets.xyz[3 * v];
    const double* p = tri.point(VertexId(v));
    if (t[0] == p[0] && t[1] == p[1] && t[2] == p[2]) continue;
    ids.push_back(VertexId(v));
    new_xyz.insert(new_xyz.end(), t, t + 3);
  }
}

RefinementCandidates boundary_refinement_points(const KdTree& vertices, const Points& edge_points,
                                                const Volume<std::uint8_t>& edge_mask, double d_max, int threads) {
  const std::size_t n = vertices.size(), m = edge_points.size();
  if (n == 0 || m == 0) return {};
  std::vector<Neighbor> nearest(m);
  vertices.nearest_batch(edge_points.x.data(), edge_points.y.data(), edge_points.z.data(), m, nearest.data(),
                         nullptr, thread_count(threads));
  return boundary_refinement_points(vertices, edge_points, nearest, edge_mask, d_max);
}

RefinementCandidates boundary_refinement_points(const KdTree& vertices, const Points& edge_points,
                                                const std::vector<Neighbor>& nearest,
                                                const Volume<std::uint8_t>& edge_mask, double d_max) {
  RefinementCandidates out;
  const std::size_t n = vertices.size(), m = edge_points.size();
  if (n == 0 || m == 0) return out;
  if (nearest.size() != m) throw Error("variational: the edge points' nearest vertices do not match the edge points");
  // Accumulators: squared distance (d_max^2 initially) and the edge point holding it.
  const double d2_max = d_max * d_max;
  std::vector<double> best_d2(n, d2_max);
  std::vector<std::uint32_t> best(n, ~std::uint32_t(0));
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t j = nearest[i].id;
    if (nearest[i].d2 < best_d2[j]) {
      best_d2[j] = nearest[i].d2;
      best[j] = std::uint32_t(i);
    }
  }
  const Grid& g = edge_mask;
  for (std::size_t j = 0; j < n; ++j) {
    if (best[j] == ~std::uint32_t(0)) continue;
    const Vec3 p = vertices.point(PointId(j));
    const Vec3 q = g.world_to_index(p);
    const std::int64_t i0 = std::int64_t(std::floor(q.x + 0.5)), j0 = std::int64_t(std::floor(q.y + 0.5)),
                       k0 = std::int64_t(std::floor(q.z + 0.5));
    const bool inside = i0 >= 0 && i0 < g.nx() && j0 >= 0 && j0 < g.ny() && k0 >= 0 && k0 < g.nz();
    if (inside && edge_mask(i0, j0, k0) != 0) continue;  // the vertex is on an image edge
    out.points.push_back(edge_points[best[j]]);
    out.vertex.push_back(std::uint32_t(j));
    out.distance.push_back(std::sqrt(best_d2[j]));
  }
  return out;
}

RefinementCandidates boundary_refinement_points(const Triangulation& tri, const Points& edge_points,
                                                const Volume<std::uint8_t>& edge_mask, double d_max, int threads,
                                                std::vector<Neighbor>* nearest_out) {
  std::vector<VertexId> ids;
  const Points pts = inserted_points(tri, ids);
  const KdTree tree(pts);
  std::vector<Neighbor> nearest(edge_points.size());
  if (tree.size() > 0)
    tree.nearest_batch(edge_points.x.data(), edge_points.y.data(), edge_points.z.data(), edge_points.size(),
                       nearest.data(), nullptr, thread_count(threads));
  RefinementCandidates out = boundary_refinement_points(tree, edge_points, nearest, edge_mask, d_max);
  for (std::uint32_t& v : out.vertex) v = ids[v];
  if (nearest_out) {
    if (tree.size() == 0) nearest.clear();
    for (Neighbor& nb : nearest) nb.id = PointId(ids[nb.id]);
    *nearest_out = std::move(nearest);
  }
  return out;
}


namespace {
void query_all(const Triangulation& tri, const Points& edge_points, int threads, EdgeNearest& en) {
  std::vector<VertexId> ids;
  const Points v = inserted_points(tri, ids);
  const KdTree vertices(v);
  en.near.assign(edge_points.size(), Neighbor{});
  if (!vertices.empty())
    vertices.nearest_batch(edge_points.x.data(), edge_points.y.data(), edge_points.z.data(), edge_points.size(),
                           en.near.data(), nullptr, threads);
  if (!vertices.empty())
    for (Neighbor& n : en.near) n.id = PointId(ids[n.id]);
  en.next = VertexId(tri.num_vertices());
  en.valid = !vertices.empty();
}

}  // namespace

// en for the current vertices of tri: a query over the vertices added since en.next, or over
// all when en is not valid or the added ones are more than a quarter of all.
void update_edge_nearest(const Triangulation& tri, const Points& edge_points, EdgeNearest& en, int threads) {
  if (edge_points.size() == 0) return;
  std::vector<VertexId> ids;
  Points added;
  if (en.valid)
    for (VertexId v = en.next; v < tri.num_vertices(); ++v)
      if (tri.is_inserted(v)) {
        const double* p = tri.point(v);
        added.push_back({p[0], p[1], p[2]});
        ids.push_back(v);
      }
  if (!en.valid || 4 * added.size() > tri.num_inserted()) {
    query_all(tri, edge_points, thread_count(threads), en);
    return;
  }
  en.next = VertexId(tri.num_vertices());
  if (added.size() == 0) return;
  const KdTree tree(added);
  std::vector<Neighbor> near(edge_points.size());
  tree.nearest_batch(edge_points.x.data(), edge_points.y.data(), edge_points.z.data(), edge_points.size(), near.data(),
                     nullptr, thread_count(threads));
  for (std::size_t i = 0; i < near.size(); ++i)
    if (near[i].d2 < en.near[i].d2) en.near[i] = {PointId(ids[near[i].id]), near[i].d2};
}

}  // namespace vseg
