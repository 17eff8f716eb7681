#include "mesh/move_constraints.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <string>
#include <utility>

#include "core/error.hpp"
#include "spatial/kdtree.hpp"
#include "surface/surface_distance.hpp"

namespace vseg {

namespace {

// A unit vector along a world axis has that coordinate exactly +-1: projections onto planes
// and lines along world axes then keep the fixed coordinates bit-exact (the box faces of an
// axis-aligned grid), so the tets keep tessellating the box exactly.
void snap_plane(Vec3 o, Vec3 n, Vec3& x) {
  for (int a = 0; a < 3; ++a)
    if (std::fabs(n[a]) == 1.0) x[a] = o[a];
}
void snap_line(Vec3 o, Vec3 d, Vec3& x) {
  for (int a = 0; a < 3; ++a)
    if (std::fabs(d[a]) == 1.0)
      for (int b = 0; b < 3; ++b)
        if (b != a) x[b] = o[b];
}

}  // namespace

Vec3 MoveConstraints::project_direction(std::uint32_t v, Vec3 d) const {
  switch (box[v]) {
    case kFixed: return {0, 0, 0};
    case kLine: return axis[v] * dot(d, axis[v]);
    case kPlane: return d - axis[v] * dot(d, axis[v]);
    default: return d;
  }
}

void MoveConstraints::set_box_planes(std::uint32_t v, std::uint8_t planes) {
  bool on[3];
  int count = 0;
  for (int a = 0; a < 3; ++a) on[a] = (planes >> (2 * a) & 3) != 0, count += on[a];
  box_planes[v] = planes;
  box[v] = count == 0 ? kFree : count == 1 ? kPlane : count == 2 ? kLine : kFixed;
  axis[v] = Vec3{};
  for (int a = 0; a < 3; ++a) {
    if (count == 2 && !on[a]) axis[v] = axis_dir[a];
    if (count == 1 && on[a]) axis[v] = normalized(cross(axis_dir[(a + 1) % 3], axis_dir[(a + 2) % 3]));
  }
}

bool MoveConstraints::project(std::uint32_t v, Vec3& x) const {
  return project_within(v, x) && !crossing_refused(v, x);
}

bool MoveConstraints::project_within(std::uint32_t v, Vec3& x) const {
  const Vec3 o = origin[v];
  const auto onto_box = [&](Vec3& p) {
    if (box[v] == kFixed) p = o;
    if (box[v] == kLine) p = o + axis[v] * dot(p - o, axis[v]), snap_line(o, axis[v], p);
    if (box[v] == kPlane) p = p - axis[v] * dot(p - o, axis[v]), snap_plane(o, axis[v], p);
  };
  onto_box(x);
  if (has_patch(v)) {
    // Within patch_band_mm of the allowed set and move_radius_mm of the start. The set: the
    // patch; on a box face, the patch's points in the face's plane (their common line); on a
    // box edge, the start; a box corner stays.
    if (box[v] == kFixed) return x = o, true;
    const auto into_band = [&](Vec3& p) {
      const Vec3 q = box[v] == kFree    ? patches->nearest(surface_id[v], p)
                     : box[v] == kPlane ? patches->nearest_in_plane(surface_id[v], p, o, axis[v])
                                        : o;
      const double off = norm(p - q);
      if (off > patch_band_mm) p = q + (p - q) * (patch_band_mm / off);
    };
    into_band(x);
    onto_box(x);
    const double len = norm(x - o);
    if (len > move_radius_mm) {
      x = o + (x - o) * (move_radius_mm / len);
      if (box[v] == kFree) into_band(x);  // on the box, the scaled point stays on its line
      onto_box(x);
    }
    return norm(x - o) <= move_radius_mm * (1 + 1e-9);
  }
  if (!surface[v] && !side[v]) return true;
  const Vec3 n = surface_normal[v];
  const double off = dot(x - surface_point[v], n);
  if (off < lo[v] || off > hi[v]) {
    x = x + n * (std::clamp(off, lo[v], hi[v]) - off);
    onto_box(x);
  }
  const Vec3 step = x - o;
  const double len = norm(step);
  if (surface[v] && len > move_radius_mm) {
    x = o + step * (move_radius_mm / len);
    onto_box(x);
  }
  const double after = dot(x - surface_point[v], n);
  const double tol = 1e-9 * std::max(1.0, std::fabs(after));
  return after >= lo[v] - tol && after <= hi[v] + tol && (!surface[v] || norm(x - o) <= move_radius_mm * (1 + 1e-9));
}

bool MoveConstraints::crosses_other_surface(std::uint32_t v, Vec3 x) const {
  if (!edge_tree || edge_tree->empty()) return false;
  const PointId e = edge_tree->nearest(x).id;
  const Vec3 pe = edge_tree->point(e);
  if (pe == surface_point[v]) return false;  // its own plane: the slab above holds
  const Vec3 ne = (*edge_normals)[e];
  const double before = dot(origin[v] - pe, ne), now = dot(x - pe, ne);
  if (std::fabs(before) < slack_mm) return false;  // started on that surface: not its side to keep
  return (before > 0) != (now > 0) || std::fabs(now) < slack_mm;
}

bool MoveConstraints::can_replace(std::uint32_t gone, std::uint32_t keep, Vec3 x) const {
  if (box[gone] == kFixed) return false;  // a box corner, or a vertex held in place (hold_vertices_at)
  if ((box_planes[gone] & ~box_planes[keep]) != 0) return false;
  if (!surface[gone]) return true;
  const double off = dot(x - surface_point[gone], surface_normal[gone]);
  return off >= lo[gone] && off <= hi[gone];
}

Vec3 SurfacePatches::nearest_in_plane(std::uint32_t e, Vec3 x, Vec3 o, Vec3 n) const {
  Vec3 best = o;
  double d2 = std::numeric_limits<double>::infinity();
  if (e + 1 >= begin.size()) return best;
  for (std::uint32_t t = begin[e]; t < begin[e + 1]; ++t) {
    // The triangle's points in the plane: its corners on it, and where its edges cross it.
    Vec3 on[3];
    int k = 0;
    for (int i = 0; i < 3 && k < 3; ++i) {
      const Vec3 u = tri[t][std::size_t(i)], w = tri[t][std::size_t((i + 1) % 3)];
      const double du = dot(u - o, n), dw = dot(w - o, n);
      const double tol = 1e-12 * (1 + norm(u - o));
      if (std::fabs(du) <= tol) on[k++] = u;
      else if (std::fabs(dw) > tol && (du > 0) != (dw > 0)) on[k++] = u + (w - u) * (du / (du - dw));
    }
    for (int i = 0; i < k; ++i)
      for (int j = i; j < k; ++j) {
        const Vec3 q = nearest_on_segment(x, on[i], on[j]);
        if (norm2(q - x) < d2) d2 = norm2(q - x), best = q;
      }
  }
  return best;
}

Vec3 SurfacePatches::nearest(std::uint32_t e, Vec3 x) const {
  if (e + 1 >= begin.size() || begin[e] == begin[e + 1]) return x;
  Vec3 best{};
  double d2 = std::numeric_limits<double>::infinity();
  for (std::uint32_t t = begin[e]; t < begin[e + 1]; ++t) {
    Vec3 q;
    const double d = point_triangle_distance2(x, tri[t][0], tri[t][1], tri[t][2], &q);
    if (d < d2) d2 = d, best = q;
  }
  return best;
}

SurfacePatches surface_patches(const Points& points, const SurfaceTriangles& surface) {
  const std::size_t n = points.size();
  const std::vector<std::uint32_t>& triangles = surface.faces;
  if (triangles.size() % 3 != 0) throw Error("surface_patches: " + std::to_string(triangles.size()) + " ids, not 3 per triangle");
  if (!surface.pinned.empty() && surface.pinned.size() != n)
    throw Error("surface_patches: " + std::to_string(surface.pinned.size()) + " pinned flags for " + std::to_string(n) + " points");
  for (std::uint32_t id : triangles)
    if (id >= n) throw Error("surface_patches: point id " + std::to_string(id) + " of " + std::to_string(n));
  const auto pinned = [&](std::size_t e) { return !surface.pinned.empty() && surface.pinned[e] != 0; };
  SurfacePatches s;
  s.begin.assign(n + 1, 0);
  for (std::uint32_t id : triangles) s.begin[id + 1] += pinned(id) ? 0 : 1;
  for (std::size_t e = 0; e < n; ++e) s.begin[e + 1] += s.begin[e] + (pinned(e) ? 1 : 0);
  s.tri.resize(s.begin[n]);
  std::vector<std::uint32_t> fill(s.begin.begin(), s.begin.end() - 1);
  for (std::size_t e = 0; e < n; ++e)
    if (pinned(e)) s.tri[fill[e]++] = {points[e], points[e], points[e]};  // the point itself
  for (std::size_t t = 0; t < triangles.size(); t += 3) {
    const std::array<Vec3, 3> tri = {points[triangles[t]], points[triangles[t + 1]], points[triangles[t + 2]]};
    for (int c = 0; c < 3; ++c)
      if (const std::uint32_t e = triangles[t + std::size_t(c)]; !pinned(e)) s.tri[fill[e]++] = tri;
  }
  return s;
}

MoveConstraints free_constraints(std::size_t nv) {
  MoveConstraints c;
  c.box.assign(nv, MoveConstraints::kFree);
  c.box_planes.assign(nv, 0);
  c.axis.assign(nv, Vec3{});
  c.origin.assign(nv, Vec3{});
  c.surface.assign(nv, 0);
  c.side.assign(nv, 0);
  c.surface_point.assign(nv, Vec3{});
  c.surface_normal.assign(nv, Vec3{});
  c.lo.assign(nv, 0);
  c.hi.assign(nv, 0);
  return c;
}

std::size_t hold_vertices_at(MoveConstraints& c, const TetMesh& mesh, const Points& points) {
  if (points.size() == 0) return 0;
  if (c.size() != mesh.num_points()) throw Error("hold_vertices_at: constraints and mesh differ in vertices");
  const KdTree tree(points);
  std::size_t held = 0;
  for (std::size_t v = 0; v < mesh.num_points(); ++v)
    if (tree.nearest(mesh.points[v]).d2 == 0) c.box[v] = MoveConstraints::kFixed, ++held;
  return held;
}

MoveConstraints move_constraints(const TetMesh& mesh, const Grid& grid, const Points& edge_points,
                                 const Points& edge_normals, const MoveConstraintParams& params) {
  const std::size_t nv = mesh.num_points();
  MoveConstraints c = free_constraints(nv);
  c.surface_id.assign(nv, MoveConstraints::kNoPoint);
  const double voxel = std::min({grid.spacing.x, grid.spacing.y, grid.spacing.z});
  // Edge points sample a surface once per voxel it crosses, so neighbouring ones can be as far
  // apart as the largest spacing (a 2 mm slice): a vertex on the surface between them is
  // within that of one of them.
  const double largest = std::max({grid.spacing.x, grid.spacing.y, grid.spacing.z});
  const double radius = params.surface_radius_mm > 0 ? params.surface_radius_mm : largest;
  const double slack = params.surface_slack_mm > 0 ? params.surface_slack_mm : 0.25 * voxel;
  const double band = params.surface_band_mm >= 0 ? params.surface_band_mm : 0.02 * voxel;
  c.move_radius_mm = params.move_radius_mm > 0 ? params.move_radius_mm : voxel;
  const double side_radius = params.side_radius_mm > 0 ? params.side_radius_mm : std::numeric_limits<double>::infinity();
  // World directions of the index axes (columns of the index-to-world matrix, normalised).
  for (int a = 0; a < 3; ++a) c.axis_dir[a] = normalized(grid.direction.col(a));
  c.slack_mm = slack;
  c.patch_band_mm = params.patch_band_mm >= 0 ? params.patch_band_mm : 0.1 * voxel;
  c.edge_tree = std::make_shared<const KdTree>(edge_points);
  {
    Points unit;
    for (std::size_t i = 0; i < edge_normals.size(); ++i) unit.push_back(normalized(edge_normals[i]));
    c.edge_normals = std::make_shared<const Points>(std::move(unit));
  }
  const KdTree& tree = *c.edge_tree;
  for (std::size_t v = 0; v < nv; ++v) {
    const Vec3 p = mesh.points[v];
    c.origin[v] = p;
    const Vec3 q = grid.world_to_index(p);
    std::uint8_t planes = 0;
    for (int a = 0; a < 3; ++a) {
      const double hi = double(grid.dims[std::size_t(a)] - 1);
      const double tol = 1e-9 * std::max(1.0, hi);
      const bool low = std::fabs(q[a]) <= tol, high = std::fabs(q[a] - hi) <= tol;
      planes |= std::uint8_t((low ? 1 : 0) << (2 * a) | (high ? 1 : 0) << (2 * a + 1));
    }
    c.set_box_planes(std::uint32_t(v), planes);
    if (tree.empty()) continue;
    const Neighbor e = tree.nearest(p);
    const double d = std::sqrt(e.d2);
    if (d > std::max(radius, side_radius)) continue;
    const Vec3 n = normalized(edge_normals[e.id]);
    if (norm2(n) == 0) continue;
    const double off = dot(p - edge_points[e.id], n);
    if (std::fabs(off) > slack || d > radius) {  // near the surface, not on it: keeps its side
      if (d > side_radius) continue;
      c.side[v] = off > 0 ? 1 : -1;
      c.surface_point[v] = edge_points[e.id];
      c.surface_normal[v] = n;
      c.lo[v] = off > 0 ? std::min(slack, off) : -std::numeric_limits<double>::infinity();
      c.hi[v] = off > 0 ? std::numeric_limits<double>::infinity() : std::max(-slack, off);
      continue;
    }
    c.surface[v] = 1;
    if (d == 0) c.surface_id[v] = std::uint32_t(e.id);  // the vertex of a known surface (header)
    c.surface_point[v] = edge_points[e.id];
    c.surface_normal[v] = n;
    c.lo[v] = std::min(-band, off);
    c.hi[v] = std::max(band, off);
  }
  return c;
}

}  // namespace vseg
