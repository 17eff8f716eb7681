// Voxel FCM: the raster baseline of the thesis (§6.3) — fuzzy C-means on voxel intensities,
// every voxel its own sample, giving a label volume to compare with the mesh segmentation.
#pragma once
#include <cstdint>

#include "cluster/fcm.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct VoxelFcmResult {
  Volume<std::int32_t> labels;  // 1..K, ordered by increasing class-centre intensity
  std::vector<double> centers;  // K, increasing
  int iterations = 0;
};

// Clusters the voxel intensities into `classes` classes (FCM with opt.m, k-means++ seeds).
VoxelFcmResult voxel_fcm(const Volume<float>& volume, int classes, const cluster::FcmOptions& opt = {});

}  // namespace vseg
