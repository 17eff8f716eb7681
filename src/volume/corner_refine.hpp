// Corner points on a smooth patch of edge surface moved onto it: SUSAN's spurious corners of
// a curved surface.
//
// SUSAN (susan3d.hpp) places a corner at the centroid of its response maximum, a voxel-level
// estimate, and on a curved surface it finds corners where there are none (a sphere of 40 mm
// radius with the 4 mm mask: 384 of them, up to 0.16 mm off the true surface, where the column
// rule puts the edge points within 0.03 mm: edge_level.hpp). The mesher inserts the corners as
// vertices and pulls vertices to them with a large weight, so their error is the surface's.
// For corner c and the edge points p_i with unit normals n_i within `radius` of it, the planes
// n_i . x = n_i . p_i give the quadric
//     E(x) = sum_i (n_i . (x - p_i))^2 = x^T A x - 2 g . x + const,  A = sum n_i n_i^T
// (the quadric error function dual contouring places its vertices by: Ju, Losasso, Schaefer &
// Warren 2002). Where A has one dominant eigenvalue (the second below planar_ratio of the
// first: one family of normals, a smooth patch), c moves along that eigenvector e to the
// minimum, x = c + e (e . (g - A c)) / lambda_1. Corners with two or three families of
// normals (a crease, a solid's corner) keep SUSAN's place: the planes' intersection would be
// the better estimate, but the edge points at a crease are the least accurate (the column
// rule does not apply there) and on the solids of bench_mesher it moved rim corners of the
// cylinder up to 0.3 mm off (0.06 before). A move beyond max_move or out of the image box
// keeps c.
//
// Opt-in (PipelineParams::corner_refine, --corner-refine), because on the scans it costs mesh
// quality: on the Cranium CT 3315 of its 4869 corners move, by 0.29 mm on average (onto the
// edge surface, near the edge points), and the mesh's tets with min dihedral >= 30 deg drop
// 99.55 -> 98.68% (vseg mesh defaults, 2026-12-25). On the solids (bench_mesher
// --corner-refine) the mean distance of the corners to the true surface: sphere 0.110 ->
// 0.009 mm, cone 0.121 -> 0.016, hemisphere 0.101 -> 0.035, box, cylinder and pyramid unchanged
// (their corners are creases and corners, kept). Corners are
// independent: OpenMP over them, the same result for any thread count.
#pragma once
#include <cstddef>

#include "core/vec3.hpp"
#include "volume/canny3d.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct CornerRefineParams {
  double radius_voxels = 1.5;  // edge points within this many voxels (the finest spacing) of the corner
  double planar_ratio = 0.01;  // a smooth patch: second eigenvalue of A at most this fraction of the first
  double max_move_voxels = 1;  // a larger move keeps the corner
};

struct CornerRefineStats {
  std::size_t moved = 0;  // onto their patch
  std::size_t kept = 0;   // a crease or corner, fewer than 3 edge points near it, or too far a move
  double mean_move_mm = 0;
};

// The symmetric 3 x 3 matrix (a00, a11, a22, a01, a02, a12): eigenvalues (descending) and unit
// eigenvectors (columns of v: v[r][k] is component r of vector k), by cyclic Jacobi rotations.
void sym3_eigen(const double a[6], double lambda[3], double v[3][3]);
// Adds v v^T to the symmetric matrix a in sym3_eigen's layout.
inline void add_outer(double a[6], Vec3 v) {
  a[0] += v.x * v.x, a[1] += v.y * v.y, a[2] += v.z * v.z;
  a[3] += v.x * v.y, a[4] += v.x * v.z, a[5] += v.y * v.z;
}

// Moves `corners` (world mm) as described above, against `edges` (positions and normals).
// grid: the image's, for the voxel-unit parameters and its box (a move that would leave the
// box of the voxel centres keeps the corner: the mesher's vertices stay in it).
CornerRefineStats refine_corners(Points& corners, const CannyResult& edges, const Grid& grid,
                                 const CornerRefineParams& params = {});

}  // namespace vseg
