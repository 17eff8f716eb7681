// Medial axis of the edge distance transform: theta-ridges of the nearest-edge map and local
// maxima of the distance (criteria in medial_axis.hpp).
#include "volume/medial_axis.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "volume/edt.hpp"

namespace vseg {

Volume<std::uint8_t> medial_axis(const Volume<float>& dist, const std::vector<std::uint32_t>& nearest,
                                 const MedialAxisParams& params) {
  if (nearest.size() != dist.num_voxels() || dist.data.size() != dist.num_voxels())
    throw Error("medial_axis: distance and nearest-edge maps have " + std::to_string(dist.data.size()) + " and " +
                std::to_string(nearest.size()) + " voxels, expected " + std::to_string(dist.num_voxels()));
  if (!(params.theta_deg > 0 && params.theta_deg < 180))
    throw Error("medial_axis: theta must be in (0, 180) degrees, got " + std::to_string(params.theta_deg));
  Volume<std::uint8_t> out(dist.grid(), 0);
  const std::int64_t nx = dist.nx(), ny = dist.ny(), nz = dist.nz();
  const double sx = dist.spacing.x, sy = dist.spacing.y, sz = dist.spacing.z;
  const double cos_t = std::cos(params.theta_deg * M_PI / 180.0);
  const float rmin = float(params.min_radius_vox * std::max({sx, sy, sz}));
  const float* D = dist.data.data();
  // Vector from voxel (i,j,k) to voxel index n, in mm. The index is split in 32-bit
  // arithmetic (n < 2^32 by edt's contract): two divisions instead of three 64-bit ones, the
  // main cost of this pass over every voxel at clinical sizes.
  const std::uint32_t unx = std::uint32_t(nx), uny = std::uint32_t(ny);
  auto vec_to = [&](std::int64_t i, std::int64_t j, std::int64_t k, std::uint32_t n) {
    const std::uint32_t row = n / unx, c = row / uny;
    const std::uint32_t a = n - row * unx, b = row - c * uny;
    return Vec3{double(std::int64_t(a) - i) * sx, double(std::int64_t(b) - j) * sy, double(std::int64_t(c) - k) * sz};
  };
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i) {
        const std::size_t p = std::size_t(i + nx * (j + ny * k));
        const float dp = D[p];
        if (!(dp > 0) || !(dp > rmin) || !std::isfinite(dp) || nearest[p] == NO_FEATURE) continue;
        bool medial = false;
        // (a) theta-ridge over the 6 face neighbours.
        const Vec3 a = vec_to(i, j, k, nearest[p]);
        const double na = norm(a);
        const std::int64_t off[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
        for (int t = 0; t < 6 && !medial; ++t) {
          const std::int64_t ii = i + off[t][0], jj = j + off[t][1], kk = k + off[t][2];
          if (ii < 0 || jj < 0 || kk < 0 || ii >= nx || jj >= ny || kk >= nz) continue;
          const std::size_t q = std::size_t(ii + nx * (jj + ny * kk));
          if (D[q] > dp || nearest[q] == NO_FEATURE || nearest[q] == nearest[p]) continue;
          const Vec3 b = vec_to(i, j, k, nearest[q]);
          const double nb = norm(b);
          if (dot(a, b) < cos_t * na * nb) medial = true;
        }
        // (b) local maximum over the 26 neighbours, interior voxels only.
        if (!medial && i > 0 && j > 0 && k > 0 && i + 1 < nx && j + 1 < ny && k + 1 < nz) {
          bool is_max = true;
          for (std::int64_t dk = -1; dk <= 1 && is_max; ++dk)
            for (std::int64_t dj = -1; dj <= 1 && is_max; ++dj)
              for (std::int64_t di = -1; di <= 1; ++di)
                if (D[std::size_t(i + di + nx * (j + dj + ny * (k + dk)))] > dp) {
                  is_max = false;
                  break;
                }
          medial = is_max;
        }
        if (medial) out.data[p] = 1;
      }
  return out;
}

}  // namespace vseg
