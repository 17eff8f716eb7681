// Local feature size on the image edges [thesis 4, "Sizing field"; 5.2 control space step 3]:
//   lfs(S) = d(S, MA) = min_{m in MA} |S - m|   (mm)
// for every edge voxel S, with MA the medial-axis voxels (medial_axis.hpp). Computed as the
// exact distance transform of MA (edt.hpp), read at the edge voxels: the "inverse distance
// transform propagating the value from the medial axis" of the thesis.
#pragma once
#include <cstdint>
#include <vector>

#include "volume/volume.hpp"

namespace vseg {

// medial: mask (1 = medial voxel); edge_voxels: #E linear voxel indices. Returns #E lfs
// values in mm. When the medial axis is empty, every lfs is the length of the volume
// diagonal (the largest feature the volume can hold).
std::vector<float> local_feature_size(const Volume<std::uint8_t>& medial, const std::vector<std::uint32_t>& edge_voxels);

}  // namespace vseg
