// Edge point smoothing: each sub-voxel edge point projected onto a quadric fitted to its
// neighbours (a moving least-squares projection along its normal).
//
// One edge point per edge voxel comes out of the detector (canny3d.hpp) and the mid-level
// localisation (edge_level.hpp). Each point is placed from its own voxel's profile, and that
// placement has an error that depends on where the surface cuts the voxel (the profile's
// samples, the interpolation between them): on the clean partial-volume sphere of bench_mesher
// (radius 48 voxels) the points lie 0.038 mm (median 0.035, up to 0.098) off the true surface,
// with no bias (signed mean -0.002 mm). The error changes from voxel to voxel, while the
// surface does not: fitting a smooth surface through a point's neighbours and moving the
// point onto it averages the error out.
//
// For edge point p with unit normal n, the neighbours are the edge points within `radius`
// (radius_voxels voxels: the cube root of the voxel volume, so an anisotropic grid counts its
// slices) whose normals are within max_angle_deg of n: the same surface, seen from the same
// side (the two faces of a thin plate, or the faces across a sharp edge, have normals far
// apart and do not mix). In a frame (t1, t2, n) at p, each neighbour q gives a height
// h = n . (q - p) over (u, v) = (t1 . (q - p), t2 . (q - p)); the weighted least-squares
// quadric
//     h(u, v) = a + b u + c v + d u^2 + e u v + f v^2,   weight (1 - |q - p|^2 / radius^2)^2
// (p itself included) fits the surface near p up to second order, curvature included, so a
// curved surface is not pulled flat. p moves to p + a n, the fit's point above p. A point keeps
// its place when fewer than min_neighbours neighbours qualify (12: twice the unknowns), when
// the fit is singular, or when |a| exceeds max_shift_voxels (a quarter of a voxel: then the
// neighbourhood is not one smooth surface, e.g. at a corner).
//
// Measured on the solids of bench_mesher (128^3, 1 mm; mean |signed distance| of the edge
// points before -> after): sphere 0.0375 -> 0.0067 mm, cone 0.0315 -> 0.0061, pyramid
// 0.0218 -> 0.0075, box 0.0022 -> 0.0027 (its faces are exact already; the few points where
// two faces meet move a little).
//
// Opt-in (PipelineParams::edge_smoothing, --edge-smoothing), because what it gains on clean
// curved surfaces it does not gain on the scans (2026-12-24, bench_mesher / vseg run):
//   solids, mean distance of the extracted surface: rows <= MC+Taubin+QEM's 15 -> 17 of 24 (sphere
//     0.0247 -> 0.0136 mm at ~40k faces, MC+Taubin+QEM 0.0132); Hausdorff distances unchanged
//   head phantom (noise 20 HU, blurred), vseg run: bone F 0.9706 -> 0.9702
//   Cranium, vseg mesh: 99.57 -> 99.29% of tets >= 30 deg (min 15.1 -> 15.4 deg)
//
// Every point is fitted to the positions before smoothing (not to neighbours already moved),
// so the result does not depend on the order or on the thread count (OpenMP over points).
// Only positions change: voxels, normals and magnitudes stay.
#pragma once
#include <cstddef>

#include "volume/canny3d.hpp"

namespace vseg {

struct EdgeSmoothingParams {
  double radius_voxels = 3;       // the neighbourhood's radius
  double max_angle_deg = 30;      // neighbours' normals within this angle of the point's
  double max_shift_voxels = 0.25;  // larger moves are refused (the point stays)
  std::size_t min_neighbours = 12;  // fewer qualifying neighbours: the point stays
};

struct EdgeSmoothingStats {
  std::size_t moved = 0, kept = 0;  // points moved / left where they were
  double mean_shift_mm = 0;         // mean |move| over the moved points
};

// Projects every edge point of `edges` onto the quadric of its neighbours (header).
EdgeSmoothingStats smooth_edge_points(CannyResult& edges, const EdgeSmoothingParams& params = {});

// The fit for one point (the kernel of smooth_edge_points, exposed for its test): the offset a
// along n of the weighted least-squares quadric through the neighbours (positions q[0..k),
// the point p among them or not), or NaN when the fit is singular. radius: the weight's.
double quadric_offset(Vec3 p, Vec3 n, const Vec3* q, std::size_t k, double radius);

}  // namespace vseg
