// Separable Gaussian smoothing with the standard deviation given in millimetres.
#pragma once
#include "core/vec3.hpp"
#include "volume/volume.hpp"

namespace vseg {

// Returns `in` convolved with a Gaussian of standard deviation sigma_mm[a] along grid axis a
// (converted to voxels with the axis spacing; 0 = no smoothing along that axis). Kernel
// truncated at 4 sigma, borders replicated (Neumann). OpenMP over lines.
Volume<float> gaussian_filter(const Volume<float>& in, Vec3 sigma_mm);

// The same into `out`, which is reused when it already has in's dimensions (no allocation:
// for repeated filtering, where allocating and first-touching a new volume each time is a
// serial cost of the same order as the filter). `out` must not alias `in`.
void gaussian_filter(const Volume<float>& in, Vec3 sigma_mm, Volume<float>& out);

}  // namespace vseg
