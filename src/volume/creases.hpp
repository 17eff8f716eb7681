// Crease points: points on the sharp edges of an edge surface (where two smooth faces meet
// at an angle: a box's edges, a cylinder's rims), for the mesher to put vertices on.
//
// Why: the edge points sample the faces, but none lies on the crease itself. At a crease the
// partial-volume image rounds the two faces into each other, the gradient there points between
// the faces, and the nearest edge points of a box's 90-degree edge sit 0.9-1.3 voxels from it
// (the column rule of edge_level.hpp puts them on the faces exactly, not on their meeting
// line). A mesh whose vertices are all on the faces cuts the crease with chords, and the tets
// along it then straddle it: on bench_mesher's box at its coarsest setting 5 of its 4878
// vertices were within half a voxel of the 922 mm of crease lines, and the surface of the tets
// inside the box reached 5.2 mm out of it there (Hausdorff 7.6x marching cubes + Taubin's).
//
// For each edge point p, with the edge points q_i (unit normals n_i) within `radius` of it:
//   1. the normals' second moment A = sum n_i n_i^T, eigenvalues l1 >= l2 >= l3 (sym3_eigen):
//      a crease has two families of normals, all perpendicular to the crease direction, so
//      l2 >= min_spread l1 (not one smooth face) and l3 <= max_flat l1 (not a corner, where
//      three faces meet); the families by two means of the normals, started from the two
//      farthest apart along e2 (l2's eigenvector): each n_i goes to the nearer mean;
//   2. each family's plane by least squares on the positions (the normal is the smallest
//      eigenvector of their covariance, oriented like the family's mean normal), trimmed:
//      points farther than trim from the plane are dropped and the plane refitted (at most
//      three times); the normals only sort the points, because near the crease they lean
//      towards each other (16-31 degrees on the box) while the positions stay on the faces;
//      each family needs min_points after trimming, an rms width of 0.3 voxel across its
//      points' long axis (a single row of points beside the crease fits any plane through
//      it: on a partial-volume box such rows gave "crease points" 1.1-1.3 voxels off the
//      crease), at least min_kept of its points (where
//      the surface curves within the radius, near a cone's apex, most of them are trimmed
//      and the plane would be a poor fit: crease points 0.17 mm off the cone without this,
//      0.05 with it) and a fitted normal within 25 degrees of its mean normal;
//   3. the angle between the planes' normals in [min_angle, max_angle] (opposite normals
//      are the two faces of a thin plate, not a crease), and the point of the planes'
//      intersection line nearest p:
//        x = p + a n_A + b n_B,  a + c b = d_A - n_A . p,  c a + b = d_B - n_B . p,  c = n_A . n_B;
//      kept when |x - p| <= max_offset.
// Every edge point near a crease gives its own point of the line, so the line is sampled at
// about the edge points' spacing; the mesher thins them by its sizing field like the edge
// points (mesh/candidates.hpp) and keeps the vertices it puts on them where they are.
// Accuracy on bench_mesher's solids (128^3, 1 voxel = 1 mm, clean partial volume, the
// pipeline's edge points): box 1352 crease points, all within 0.0017 mm of its edges (mean
// 0.0007); |sdf| of the points on the cylinder's rims 0.002 mean / 0.007 max (640 points),
// hemisphere 0.005 / 0.015 (320), pyramid 0.005 / 0.016 (1928), cone 0.030 / 0.048 (356, its
// rim and the curved side near the apex); the sphere has none. With radius 2 the trimmed
// families were too small and none was found.
// The mesher (PipelineParams::creases, `--creases` on vseg run / vseg mesh / bench_mesher):
// the crease points are thinned ahead of the edge points (mesh/adapt.cpp, edge_candidates);
// a mesh edge that passes through a crease point's voxel is split at that crease point
// (mesh/edge_split.hpp, ImageEdges::crease_of_voxel: the edge voxels leave a gap along the
// crease, through which an edge would otherwise join the two sides of the surface unsplit);
// and a vertex exactly at a crease point is never moved by the variational step nor by the
// sliver removal, which never contracts it away either (mesh/move_constraints.hpp,
// hold_vertices_at). bench_mesher --creases, 2026-12-25, mean distance of the solids'
// surfaces to the true ones (K16_T27 / T18 / T12 / T8, mm; MC + Taubin + QEM's about 0.05,
// 0.047, 0.034, 0.037, 0.043 for box, cylinder, cone, hemisphere, pyramid):
//   box         0.0945 0.0506 0.0271 0.0184 -> 0.0272 0.0163 0.0162 0.0102
//   cylinder    0.0624 0.0360 0.0200 0.0144 -> 0.0404 0.0245 0.0173 0.0125
//   cone        0.0150 0.0138 0.0140 0.0155 -> 0.0137 0.0121 0.0130 0.0131
//   hemisphere  0.0140 0.0126 0.0134 0.0150 -> 0.0136 0.0117 0.0123 0.0125
//   pyramid     0.0194 0.0142 0.0144 0.0179 -> 0.0124 0.0093 0.0084 0.0096
//   sphere unchanged (no creases); rows <= the baseline's mean 20 -> 22 of 24 (the sphere's
//   two coarsest are left); without the splitting at crease points the box's were 0.0400
//   0.0191 0.0164 0.0118 and the cylinder's 0.0478 (above the baseline) 0.0265 0.0186 0.0132.
//   The Hausdorff distances move both ways (rows <= the baseline's 5 -> 3; box at T27 5.2 ->
//   5.9 mm, cylinder 5.4 -> 5.0, cone at T18 0.99 -> 0.94, pyramid at T12 0.96 -> 0.97): their
//   worst points are vertices outside the solid that a coarse tet inside it still reaches,
//   near a crease or corner, which vertices on the creases do not prevent. Opt-in because of
//   the scans: on the Cranium CT the mesh's tets >= 30 deg drop 99.55 -> 99.31% (min
//   dihedral 18.9 -> 17.6 deg), below the goal of 99.5%; the head phantom's mesh is
//   unchanged (27.8 deg, 99.98%).
// Independent per edge point: OpenMP, the same points in edge point order for any thread count.
#pragma once
#include <cstddef>

#include "core/mesh.hpp"
#include "volume/canny3d.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct CreaseParams {
  double radius_voxels = 3;       // the neighbourhood, in voxels of the finest spacing
  double min_spread = 0.1;        // l2 / l1 at least this: two families of normals
  double max_flat = 0.02;         // l3 / l1 at most this: not three
  double trim_voxels = 0.05;      // a family's points farther from its plane are dropped
  std::size_t min_points = 5;     // per family, after trimming
  double min_kept = 0.7;          // and at least this fraction of the family (a curved patch loses more)
  double min_angle_deg = 25;      // between the two planes' normals
  double max_angle_deg = 155;
  double max_offset_voxels = 1.5;  // from the edge point to its crease point
};

struct CreaseStats {
  std::size_t points = 0;  // crease points found
  std::size_t edge_points = 0;
};

// The crease points of `edges` (positions and normals, world mm), in edge point order; grid:
// the image's (the voxel unit of the parameters). Throws Error for parameters out of range.
Points crease_points(const CannyResult& edges, const Grid& grid, const CreaseParams& params = {},
                     CreaseStats* stats = nullptr);

}  // namespace vseg
