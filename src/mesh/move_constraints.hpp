// Where each vertex of the mesh may go while the mesh is improved (mesh/improve.hpp).
//
//   box vertices      a vertex on the image box keeps its place on it: a box corner is
//                     fixed, a vertex on a box edge slides along that edge, one on a box face
//                     within that face's plane. The tets then keep tessellating the box.
//   surface vertices  a vertex on an image edge surface (within `surface_radius_mm` of an
//                     edge point and within +-`surface_slack_mm` of the tangent plane there,
//                     the quarter of a voxel) slides along it: its offset from that
//                     plane stays within +-`surface_band_mm` (a fiftieth of a voxel), or
//                     between that and its starting offset, so it never moves farther off the
//                     plane than it was; and it moves at most `move_radius_mm` from where it
//                     started (so that the plane stays a good model of the surface). The band
//                     is narrow because the surface the classifier extracts runs through these
//                     vertices: on the solids of bench_mesher a band of a quarter voxel
//                     doubled the mean distance to the true surface, and a twentieth gave a
//                     ~10% larger one than no band at all (sphere, ~6k faces); a fiftieth
//                     is the compromise with the tet quality (2026-12-24).
//   side vertices     every other vertex (within `side_radius_mm` of an edge point; by
//                     default at any distance) keeps its side of the tangent plane at its
//                     nearest edge point, at least `surface_slack_mm` off it: side[v] = +-1.
//                     (A radius of three voxels left the vertices of coarse meshes free, and
//                     flips then joined vertices 4 mm inside a sphere to vertices 4 mm
//                     outside it, edges through the surface.) A tet with
//                     corners on both sides crosses the surface; the improvement never adds
//                     such tets (their faces would put off-surface vertices on the surface
//                     the classifier extracts).
//                     The plane at one edge point does not see the other surfaces near a
//                     vertex (inside a thin skull the nearest edge point may be the
//                     diploe's, and the outer table is a millimetre away): a side vertex
//                     also may not take a place x whose own nearest edge point E' (other than
//                     its own) has x on the other side of E''s tangent plane than its start,
//                     or within surface_slack_mm of it. On the CT head phantom the sliver
//                     removal without this test lost 0.014 of the bone oracle F (tets moved
//                     across the skull surfaces; smoothing off, it lost none).
//   other vertices    (no edge point within side_radius_mm, or none at all) free.
// A vertex can be both (a surface touching the box): both hold.
//
// Surface patches (optional, `patches`): when the surface is known as triangles between the
// edge points (the interfaces of a segmented mesh, label_interface_points), a surface vertex
// slides on the triangles around its edge point (its umbrella: surface_id) instead of on the
// tangent plane: it moves within `patch_band_mm` of the umbrella (a tenth of a voxel) and
// move_radius_mm of its start; on a box face, within that band of the umbrella's line in the
// face; on a box edge, within it of its start; a box corner stays. The surface's shape then changes only where the new
// faces cut across the old ones (chords of a curved umbrella), not by a tangent plane lifting
// off a curved surface by up to (radius^2 x curvature) and tilting the faces across ridges.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/mesh.hpp"
#include "core/vec3.hpp"
#include "spatial/kdtree.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct MoveConstraintParams {
  double surface_radius_mm = 0;  // <= 0: one voxel (the smallest spacing)
  double surface_slack_mm = 0;   // <= 0: a quarter voxel (who is a surface vertex)
  double surface_band_mm = -1;   // < 0: a fiftieth of a voxel (how far off the plane it may move)
  double move_radius_mm = 0;     // <= 0: one voxel
  double side_radius_mm = 0;     // <= 0: unbounded (every vertex with an edge point keeps a side)
  double patch_band_mm = -1;     // < 0: a tenth of a voxel (how far off its patch a vertex may move)
};

// Per edge point, the surface triangles around it (CSR: the triangles of point e are
// tri[begin[e] .. begin[e + 1]), three corners each, mm).
struct SurfacePatches {
  std::vector<std::uint32_t> begin;
  std::vector<std::array<Vec3, 3>> tri;
  // The point of edge point e's triangles nearest to x (x itself when e has none).
  Vec3 nearest(std::uint32_t e, Vec3 x) const;
  // The point nearest to x of the part of those triangles in the plane through o with unit
  // normal n (o when none meets it).
  Vec3 nearest_in_plane(std::uint32_t e, Vec3 x, Vec3 o, Vec3 n) const;
};
// A surface as triangles between edge points: 3 point ids per triangle, and per point (empty:
// none) whether it is pinned (a point where several surfaces meet: sliding on either would
// move the other).
struct SurfaceTriangles {
  std::vector<std::uint32_t> faces;
  std::vector<std::uint8_t> pinned;
};
// The patches of `surface` over `points`: a pinned point's patch is the point itself.
SurfacePatches surface_patches(const Points& points, const SurfaceTriangles& surface);
// (Nearest points on the triangles: point_triangle_distance2, surface/surface_distance.hpp.)

struct MoveConstraints {
  enum Kind : std::uint8_t { kFree = 0, kPlane = 1, kLine = 2, kFixed = 3 };
  std::vector<std::uint8_t> box;       // #V: Kind on the box
  std::vector<std::uint8_t> box_planes;  // #V: bit 2a (index axis a at 0) and 2a + 1 (at its end)
  std::vector<Vec3> axis;              // #V: plane normal / line direction (unit)
  std::vector<Vec3> origin;            // #V: the starting position
  std::vector<std::uint8_t> surface;   // #V: 1 for surface vertices
  std::vector<std::int8_t> side;       // #V: +-1 for near vertices, 0 otherwise
  std::vector<Vec3> surface_point;     // #V: the nearest edge point (surface and near vertices)
  std::vector<Vec3> surface_normal;    // #V: its unit normal
  std::vector<double> lo, hi;          // #V: allowed offset along surface_normal, mm (hi = +inf
                                       // or lo = -inf for near vertices)
  Vec3 axis_dir[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};  // the grid's index axes in world space (unit)
  double move_radius_mm = 0;
  double slack_mm = 0;                          // surface_slack_mm as resolved
  double patch_band_mm = 0;                     // how far off its patch a vertex may move
  std::shared_ptr<const KdTree> edge_tree;      // the edge points (null: no crossing test)
  std::shared_ptr<const Points> edge_normals;   // their unit normals
  std::shared_ptr<const SurfacePatches> patches;  // null: tangent planes only (header)
  std::vector<std::uint32_t> surface_id;        // per vertex (may be shorter: none), its
                                                // surface vertex's edge point (kNoPoint: none)
  static constexpr std::uint32_t kNoPoint = 0xffffffffu;
  // True when vertex v is a surface vertex with a patch to slide on (header).
  bool has_patch(std::uint32_t v) const {
    return patches && surface[v] && v < surface_id.size() && surface_id[v] != kNoPoint;
  }

  std::size_t size() const { return box.size(); }
  // The point nearest to x that vertex v may take: x projected onto its box face or edge (a
  // box corner: its origin), its surface offset clamped, its displacement capped. Returns
  // false when the projections cannot all be met (the caller then keeps the vertex).
  bool project(std::uint32_t v, Vec3& x) const;
  // project is project_within (every constraint but the last, x moved the same way) and then
  // not crossing_refused (a side vertex off the patches whose x crosses_other_surface): the
  // smoothing's line search asks the last one, a nearest-edge-point query, only where its
  // answer matters.
  bool project_within(std::uint32_t v, Vec3& x) const;
  bool crossing_refused(std::uint32_t v, Vec3 x) const { return !has_patch(v) && side[v] && crosses_other_surface(v, x); }
  // For a side vertex v at x: true when x's nearest edge point, other than v's own, has x on
  // the other side of its tangent plane than v's start, or within slack_mm of it (header).
  bool crosses_other_surface(std::uint32_t v, Vec3 x) const;
  // True when vertex `keep` at its place meets every constraint of vertex `gone`: on each box
  // plane `gone` lies on, and (for a surface vertex) within its surface slab; never for a
  // kFixed `gone` (a box corner, or a vertex held by hold_vertices_at). An edge contraction
  // that removes `gone` then loses no box corner, edge or face, no surface and no held vertex.
  bool can_replace(std::uint32_t gone, std::uint32_t keep, Vec3 keep_position) const;
  // The part of a direction vertex v may move along (projected onto its box plane or line).
  Vec3 project_direction(std::uint32_t v, Vec3 d) const;
  // Puts vertex v on the box planes of `planes` (box_planes bits): the box kind and axis of a
  // vertex on those planes (one plane: kPlane with its normal; two: kLine along their common
  // edge; three: kFixed; none: kFree).
  void set_box_planes(std::uint32_t v, std::uint8_t planes);
};

// Constraints for the vertices of `mesh` on `grid`'s box and near the image edges
// (edge_points, with unit normals edge_normals; both may be empty).
MoveConstraints move_constraints(const TetMesh& mesh, const Grid& grid, const Points& edge_points,
                                 const Points& edge_normals, const MoveConstraintParams& params = {});
// Every vertex free (tests, meshes without an image).
MoveConstraints free_constraints(std::size_t num_vertices);
// The vertices of `mesh` exactly at one of `points` (the crease points, volume/creases.hpp)
// become kFixed: never moved, never contracted away. Returns how many.
std::size_t hold_vertices_at(MoveConstraints& c, const TetMesh& mesh, const Points& points);

}  // namespace vseg
