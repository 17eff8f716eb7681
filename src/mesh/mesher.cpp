#include "mesh/mesher.hpp"

#include <algorithm>
#include <cmath>

#include "core/report.hpp"

namespace vseg {

namespace {

// One adaptation and its sliver removal. With a vertex target (the user's --max-vertices,
// `target`), the sliver removal's insertions stop at 9% above it: each stage may insert a
// tenth of its input's vertices, and without the cap that drift alone could miss the
// target's +-10% and cost a second round (the labelled mode at 69.5k vertices, 2026-12-24).
MesherResult one_round(const Triangulation* initial, const Grid& grid, const Volume<float>& h, const CannyResult& edges,
                       const Points& corners, const MeshParams& params, std::size_t target, int threads, bool slivers) {
  MesherResult r;
  {
    StageTimer t("adaptation");
    r.adapt = initial ? adapt_mesh(*initial, h, edges, corners, params, threads)
                      : adapt_mesh(h, edges, corners, params, threads);
  }
  r.mesh = r.adapt.tri.to_tet_mesh();
  if (!slivers) return r;
  StageTimer t("sliver removal");
  ImproveParams ip;
  if (target > 0) ip.max_vertices = std::size_t(std::floor(1.09 * double(target)));
  r.slivers = remove_slivers(r.mesh, grid, edges, ip);
  return r;
}

double miss(std::size_t count, std::size_t target) {
  return std::fabs(double(count) - double(target)) / double(target);
}

}  // namespace

namespace {

MesherResult run_axis_aligned(const Triangulation* initial, const Grid& grid, const Volume<float>& h,
                              const CannyResult& edges, const Points& corners, const MeshParams& params, int threads,
                              bool slivers);

// World mm -> the grid's own frame (origin at voxel 0, axes along the grid's) and back: for an
// orthonormal direction a rigid map, so Delaunay tets and angles are the same in both.
// frame_map is the matrix of world -> frame, the inverse of to_world's: the transpose for an
// orthonormal direction, the inverse otherwise (a sheared grid: the frame is then an affine
// image of the world, and a world -> frame -> world round trip must still give back the
// points). Computed once per conversion loop.
Mat3 frame_map(const Grid& g) {
  const Mat3 t = transpose(g.direction), dtd = t * g.direction;
  double off = 0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) off = std::max(off, std::fabs(dtd(r, c) - (r == c ? 1.0 : 0.0)));
  return off <= 1e-12 ? t : inverse(g.direction);
}
Vec3 to_world(const Grid& g, Vec3 q) { return g.origin + g.direction * q; }
// A point of the frame clamped into the box and put exactly on a face within 1e-9 of the box's
// extent (points rotated into the frame land a rounding error off the faces they were on).
Vec3 into_frame_box(const Grid& g, Vec3 p) {
  const double extent[3] = {double(g.dims[0] - 1) * g.spacing.x, double(g.dims[1] - 1) * g.spacing.y,
                            double(g.dims[2] - 1) * g.spacing.z};
  for (int a = 0; a < 3; ++a) {
    const double tol = 1e-9 * std::max(1.0, extent[a]);
    p[a] = std::clamp(p[a], 0.0, extent[a]);
    if (p[a] < tol) p[a] = 0;
    if (p[a] > extent[a] - tol) p[a] = extent[a];
  }
  return p;
}
// A world point in g's frame, into the frame's box; m = frame_map(g).
Vec3 into_frame(const Grid& g, const Mat3& m, Vec3 p) { return into_frame_box(g, m * (p - g.origin)); }

// The grid's frame: the same dims and spacing, axis-aligned at the origin.
Grid frame_grid(const Grid& g) {
  Grid local = g;
  local.direction = Mat3::identity();
  local.origin = {0, 0, 0};
  return local;
}

// Edge points (or other surface samples) in the grid's frame: positions into the frame's box,
// normals by the transpose of the direction (a normal is a covector: n . (D q) = (D^T n) . q).
CannyResult surfaces_in_frame(const Grid& g, const CannyResult& world) {
  CannyResult local = world;
  const Mat3 m = frame_map(g);
  for (std::size_t i = 0; i < world.position.size(); ++i) {
    local.position.set(i, into_frame(g, m, world.position[i]));
    local.normal.set(i, transpose(g.direction) * world.normal[i]);
  }
  for (std::size_t i = 0; i < world.creases.size(); ++i) local.creases.set(i, into_frame(g, m, world.creases[i]));
  return local;
}

}  // namespace

MesherResult run_mesher(const Triangulation* initial, const Grid& grid, const Volume<float>& h,
                        const CannyResult& edges, const Points& corners, const MeshParams& params, int threads,
                        bool sliver_removal) {
  if (grid.direction == Mat3::identity())
    return run_axis_aligned(initial, grid, h, edges, corners, params, threads, sliver_removal);
  // An oblique grid: its box faces are not planes in world coordinates (index_to_world rounds
  // the points of a face off it), so the mesher runs in the grid's frame, where the box is
  // axis-aligned and exact, and the mesh is mapped back.
  const Grid local = frame_grid(grid);
  Volume<float> h_local = h;
  static_cast<Grid&>(h_local) = local;
  CannyResult e_local = surfaces_in_frame(grid, edges);
  static_cast<Grid&>(e_local.edges) = local;
  Points c_local = corners;
  const Mat3 m = frame_map(grid);
  for (std::size_t i = 0; i < corners.size(); ++i) c_local.set(i, into_frame(grid, m, corners[i]));
  (void)initial;  // the caller's triangulation is in world mm: rebuilt in the frame
  MesherResult r = run_axis_aligned(nullptr, local, h_local, e_local, c_local, params, threads, sliver_removal);
  for (std::size_t v = 0; v < r.mesh.num_points(); ++v) r.mesh.points.set(v, to_world(grid, r.mesh.points[v]));
  return r;
}

namespace {

MesherResult run_axis_aligned(const Triangulation* initial, const Grid& grid, const Volume<float>& h,
                              const CannyResult& edges, const Points& corners, const MeshParams& params, int threads,
                              bool slivers) {
  const std::size_t target = params.max_vertices > 0 ? std::size_t(params.max_vertices) : 0;
  MesherResult first = one_round(initial, grid, h, edges, corners, params, target, threads, slivers);
  if (target == 0 || first.mesh.num_points() == 0 || miss(first.mesh.num_points(), target) <= 0.1) return first;
  MeshParams again = params;
  again.max_vertices =
      std::uint64_t(std::max(1.0, std::round(double(target) * double(target) / double(first.mesh.num_points()))));
  MesherResult second = one_round(nullptr, grid, h, edges, corners, again, target, threads, slivers);
  second.rounds = 2;
  if (miss(second.mesh.num_points(), target) < miss(first.mesh.num_points(), target)) return second;
  first.rounds = 2;
  return first;
}

}  // namespace

ImproveResult remove_slivers_on_grid(TetMesh& mesh, const Grid& grid, const CannyResult& surfaces,
                                     std::uint64_t max_vertices, const SurfaceTriangles* surface) {
  StageTimer t("sliver removal");
  ImproveParams ip;
  if (max_vertices > 0) ip.max_vertices = std::size_t(std::floor(1.09 * double(max_vertices)));
  if (grid.direction == Mat3::identity()) return remove_slivers(mesh, grid, surfaces, ip, surface);
  // An oblique grid: in its frame (run_mesher), the box vertices exactly on their planes again.
  const Grid local = frame_grid(grid);
  const CannyResult s_local = surfaces_in_frame(grid, surfaces);
  const Mat3 m = frame_map(grid);
  for (std::size_t v = 0; v < mesh.num_points(); ++v) mesh.points.set(v, into_frame(grid, m, mesh.points[v]));
  ImproveResult r = remove_slivers(mesh, local, s_local, ip, surface);
  for (std::size_t v = 0; v < mesh.num_points(); ++v) mesh.points.set(v, to_world(grid, mesh.points[v]));
  return r;
}

}  // namespace vseg
