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
//     0 .. n-1 on each axis).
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
};

// #E = number of edge voxels; the per-edge arrays are ordered by increasing voxel index.
struct CannyResult {
  Volume<std::uint8_t> edges;          // on the input grid, 1 = edge voxel, 0 otherwise
  std::vector<std::uint32_t> voxel;    // #E linear voxel indices
  Points position;                     // #E sub-voxel edge positions, world mm
  Points normal;                       // #E unit gradient directions (world frame, towards brighter)
  std::vector<float> magnitude;        // #E |grad S| at the voxel (intensity per mm)
};

// Throws Error for low > high, negative thresholds or sigma. 32-bit voxel indices cap the
// volume at 2^32 - 1 voxels. OpenMP over voxels for stages 1-3 and 5; hysteresis is a
// sequential flood fill. Output independent of the number of threads.
CannyResult canny_3d(const Volume<float>& in, const CannyParams& params);

}  // namespace vseg
