// Lab 04: the exact Euclidean distance transform, separable, anisotropic
// (labs/04-edt/README.md). Geometry: volume/volume.hpp (x fastest, index i + nx (j + ny k),
// spacing s = (sx, sy, sz) in mm).
#pragma once
#include <cstdint>
#include <vector>

#include "volume/volume.hpp"

namespace lab04 {

// Step 1: the lower envelope of parabolas on one line of n samples:
//   d[q] = min_r ( w (q - r)^2 + f[r] ),   q, r = 0 .. n-1,   w > 0,
// f[r] = +inf allowed (no parabola at r); arg[q] = the minimising r, or -1 when every f is
// +inf (d[q] = +inf then). O(n).
void envelope_1d(const double* f, std::int64_t n, double w, double* d, std::int64_t* arg);

// Steps 2-3: squared distance (mm^2) from every voxel centre to the nearest non-zero voxel of
// `features`, +inf everywhere when there is none; the grid of the input. With `nearest`,
// also the linear index of a nearest feature voxel (0xffffffff when there is none).
vseg::Volume<double> edt_squared(const vseg::Volume<std::uint8_t>& features,
                                 std::vector<std::uint32_t>* nearest = nullptr);

}  // namespace lab04
