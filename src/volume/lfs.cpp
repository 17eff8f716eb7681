// Local feature size on edges: distance from each edge voxel to the nearest medial-axis voxel.
#include "volume/lfs.hpp"

#include <cmath>
#include <string>

#include "volume/edt.hpp"

namespace vseg {

std::vector<float> local_feature_size(const Volume<std::uint8_t>& medial, const std::vector<std::uint32_t>& edge_voxels) {
  for (std::uint32_t n : edge_voxels)
    if (n >= medial.num_voxels())
      throw Error("local_feature_size: edge voxel index " + std::to_string(n) + " outside the volume");
  const Volume<float> d = edt(medial);
  const double diag = std::sqrt(std::pow(double(medial.nx()) * medial.spacing.x, 2) +
                                std::pow(double(medial.ny()) * medial.spacing.y, 2) +
                                std::pow(double(medial.nz()) * medial.spacing.z, 2));
  std::vector<float> out(edge_voxels.size());
  for (std::size_t e = 0; e < edge_voxels.size(); ++e) {
    const float v = d.data[edge_voxels[e]];
    out[e] = std::isfinite(v) ? v : float(diag);
  }
  return out;
}

}  // namespace vseg
