// 3-D Canny edge detector [Canny 1986, extended to 3-D; thesis 5.1].
//
// Stages:
//  1. S = G_sigma * I (gaussian_filter, sigma in mm; 0 = none);
//  2. g = grad S by central differences in mm (gradient.hpp), M = |g|;
//  3. non-maximum suppression along the gradient line: with u = g/|g| and the step
//     h = min spacing (mm), the neighbours q+- = p +- h u are sampled by trilinear
//     interpolation of M; p survives when M(p) > M(q-) and M(p) >= M(q+) and M(p) >= low;
//  4. hysteresis: survivors with M >= high seed the edge set, which grows through
//     26-connected survivors (M >= low);
//  5. sub-voxel position of each edge voxel: the vertex of the parabola through
//     (-h, M(q-)), (0, M(p)), (h, M(q+)) along u:
//       delta = h (M- - M+) / (2 (M- - 2 M0 + M+)),  |delta| <= h/2,  x = p + delta u,
//     then refined twice by the same formula with the three samples re-centred on x
//     (delta accumulated, still |delta| <= h/2), and clamped to the image box (index
//     0 .. n-1 on each axis);
//  6. curvature correction (CannyParams::curvature_correction): on a curved boundary the
//     maximum of |grad S| lies off the boundary, towards its centre of curvature, by
//     sigma^2 H (H the mean curvature, (k1 + k2) / 2: 0.022 mm for a ball of radius 45 mm
//     and sigma 1 mm, measured on bench_mesher's sphere, where it was most of the edge
//     points' error). The position moves back along u by
//       c = (sigma^2 / 2) div u,    div u = (trace Hess S - u^T (Hess S) u) / |grad S|
//     (unit_gradient_divergence; div u = -(k1 + k2) where the boundary bends towards the
//     brighter side, as a bright ball's does, so c moves its points outwards), at most h/2.
//     On bench_mesher's solids (128^3, clean partial volume, sigma 1 mm) the mean distance of
//     the edge points to the true surface went from 0.035 to 0.023 mm on the sphere and from
//     0.044 to 0.034 mm on the box, whose edges' points (the worst, 0.70 mm) moved to 0.34 mm.
//
// Thresholds are in units of |grad S| (intensity per mm). For a step of height A smoothed
// with sigma (mm) the peak is A / (sigma sqrt(2 pi)) ~ 0.4 A / sigma.
#pragma once
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct CannyParams {
  double sigma_mm = 1.0;  // Gaussian pre-smoothing (mm), 0 = none
  double low = 0.05;      // hysteresis thresholds on |grad S|, intensity per mm; low <= high
  double high = 0.15;
  bool curvature_correction = true;  // stage 6
};

// #E = number of edge voxels; the per-edge arrays are ordered by increasing voxel index.
struct CannyResult {
  Volume<std::uint8_t> edges;          // on the input grid, 1 = edge voxel, 0 otherwise
  std::vector<std::uint32_t> voxel;    // #E linear voxel indices
  Points position;                     // #E sub-voxel edge positions, world mm
  Points normal;                       // #E unit gradient directions (world frame, towards brighter)
  std::vector<float> magnitude;        // #E |grad S| at the voxel (intensity per mm)
  Points creases;                      // points on the creases of the edge surface (volume/creases.hpp),
                                       // world mm; empty unless a caller found them
};

// The divergence of the unit gradient field u = grad S / |grad S| at voxel (i, j, k) of S,
// 1/mm: minus the sum of the principal curvatures of the level surface through the voxel,
// from the Hessian of S by central differences (grid axes, with the spacing). 0 on the
// volume's border and where grad S = 0.
double unit_gradient_divergence(const Volume<float>& S, std::int64_t i, std::int64_t j, std::int64_t k);

// Trilinear interpolation of v at continuous index (x, y, z), clamped to the grid: the
// detector's sampling (stages 3 and 5), also used by edge_level.hpp.
double trilinear_clamped(const Volume<float>& v, double x, double y, double z);

// Throws Error for low > high, negative thresholds or sigma. 32-bit voxel indices cap the
// volume at 2^32 - 1 voxels. OpenMP over voxels for stages 1-3 and 5; hysteresis is a
// sequential flood fill. Output independent of the number of threads.
CannyResult canny_3d(const Volume<float>& in, const CannyParams& params);

}  // namespace vseg
