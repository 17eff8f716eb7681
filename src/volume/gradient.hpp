// Image gradient by central differences in millimetres.
//
//   dI/du_a (i) = (I(i + e_a) - I(i - e_a)) / (2 s_a)      (interior)
// with borders replicated (I(-1) = I(0), I(n) = I(n-1)), so at a border the difference is
// one-sided over half the stencil: (I(1) - I(0)) / (2 s_a). u_a is the mm coordinate along
// grid axis a (spacing s_a); the world gradient is direction * (g_i, g_j, g_k) for the
// orthonormal direction matrix of the grid.
#pragma once
#include <algorithm>
#include <cstdint>

#include "core/vec3.hpp"
#include "volume/volume.hpp"

namespace vseg {

// Three volumes on the grid of the input: components along grid axes i, j, k, in
// intensity units per mm.
struct GradientField {
  Volume<float> gi, gj, gk;
};

// Full gradient field (3 x #voxels floats). OpenMP over slices.
GradientField gradient_central(const Volume<float>& in);

// |grad I| per voxel, in intensity units per mm, without storing the components.
Volume<float> gradient_magnitude(const Volume<float>& in);

// Gradient at one voxel (grid axes, per mm), same stencil as gradient_central.
inline Vec3 gradient_at(const Volume<float>& v, std::int64_t i, std::int64_t j, std::int64_t k) {
  const std::int64_t nx = v.nx(), ny = v.ny(), nz = v.nz();
  const std::int64_t sx = 1, sy = nx, sz = nx * ny;
  const float* p = v.data.data() + v.index(i, j, k);
  const float* xm = p - (i > 0 ? sx : 0);
  const float* xp = p + (i + 1 < nx ? sx : 0);
  const float* ym = p - (j > 0 ? sy : 0);
  const float* yp = p + (j + 1 < ny ? sy : 0);
  const float* zm = p - (k > 0 ? sz : 0);
  const float* zp = p + (k + 1 < nz ? sz : 0);
  return {double(*xp - *xm) / (2 * v.spacing.x), double(*yp - *ym) / (2 * v.spacing.y),
          double(*zp - *zm) / (2 * v.spacing.z)};
}

}  // namespace vseg
