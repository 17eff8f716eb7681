// Resampling a volume onto a grid of other dimensions or spacing, over the same image box.
//
// Geometry (voxel-centre convention, volume/volume.hpp): the new grid keeps the direction
// and the centre of the image box, c = origin + D * diag(s) * (n - 1) / 2, per axis a
//   by size:     m_a given,  s'_a = s_a * n_a / m_a       (the box [-1/2, n - 1/2] kept exactly)
//   by spacing:  s'_a given, m_a = max(1, round(n_a * s_a / s'_a))
//   origin' = c - D * diag(s') * (m - 1) / 2.
// Output voxel i' of axis a sits at the continuous input index
//   x_a(i') = ((n_a - 1) s_a / 2 - (m_a - 1) s'_a / 2 + i' s'_a) / s_a.
// Interpolation is separable (the tensor product of 1-D kernels, one axis after the other):
//   linear:  w(t) = 1 - |t| on |t| < 1 (trilinear)
//   cubic:   Keys' kernel with a = -1/2 (Catmull-Rom; interpolating, reproduces quadratics)
//            w(t) = 3/2|t|^3 - 5/2|t|^2 + 1 on |t| <= 1, -1/2|t|^3 + 5/2|t|^2 - 4|t| + 2 on 1 < |t| < 2
//   nearest: the input voxel whose centre is nearest (ties to the lower index), for labels.
// Borders replicated (indices clamped). The cubic kernel may overshoot at steps (by up to
// ~7% of the step); the values are not clamped.
// Cost: one 1-D pass per axis, OpenMP over lines; the same result for any thread count.
#pragma once
#include <array>
#include <cstdint>
#include <string>

#include "core/vec3.hpp"
#include "volume/volume.hpp"

namespace vseg {

enum class ResampleKernel { nearest, linear, cubic };

// "nearest", "linear" (also "trilinear") or "cubic"; throws Error otherwise.
ResampleKernel parse_resample_kernel(const std::string& name);
const char* resample_kernel_name(ResampleKernel k);

// The grid of the header's rules for new dimensions (each >= 1) or a new spacing (each > 0).
// Throws Error on invalid values.
Grid resampled_grid_by_size(const Grid& in, const std::array<std::int64_t, 3>& dims);
Grid resampled_grid_by_spacing(const Grid& in, Vec3 spacing_mm);

// `in` sampled on `out_grid`, which must be one of the two grids above (same box centre and
// direction as in; checked: throws Error otherwise).
Volume<float> resample(const Volume<float>& in, const Grid& out_grid, ResampleKernel kernel);

// The slow obviously-correct twin for the tests: every output voxel by the direct
// tensor-product sum over its (2 or 4)^3 input neighbours, in double.
Volume<float> resample_reference(const Volume<float>& in, const Grid& out_grid, ResampleKernel kernel);

}  // namespace vseg
