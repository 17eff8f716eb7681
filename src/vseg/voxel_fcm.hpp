// Voxel FCM: the raster baseline of the thesis (§6.3) — fuzzy C-means on voxel intensities,
// giving a label volume to compare with the mesh segmentation.
//
// Over the histogram. With one feature, FCM's objective and both of its updates are sums over
// the samples of terms that depend on the sample only through its value, so the voxels of
// equal value can be one sample weighted by their count: the iterations then cost O(bins)
// instead of O(voxels). The voxel values are put in `bins` equal bins over [min, max] and each
// bin is one sample at the mean of its voxels (exact for integer data with at most `bins`
// distinct values, e.g. CT in HU, where every bin holds one value; otherwise every value moves
// by less than one bin width, (max - min) / bins, so the centres do too). Each voxel then takes
// the class of largest membership, i.e. of the nearest centre (ties: the lower class).
// voxel_fcm_exact runs FCM on every voxel (the slow twin of the tests).
#pragma once
#include <cstdint>

#include "cluster/fcm.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct VoxelFcmResult {
  Volume<std::int32_t> labels;  // 1..K, ordered by increasing class-centre intensity
  std::vector<double> centers;  // K, increasing
  int iterations = 0;
  std::size_t samples = 0;      // histogram bins used (non-empty)
};

// Clusters the voxel intensities into `classes` classes (FCM with opt.m, k-means++ seeds), or
// into as many as there are occupied bins when there are fewer (a binary mask: two).
VoxelFcmResult voxel_fcm(const Volume<float>& volume, int classes, const cluster::FcmOptions& opt = {},
                         std::size_t bins = 65536);
VoxelFcmResult voxel_fcm_exact(const Volume<float>& volume, int classes, const cluster::FcmOptions& opt = {});

}  // namespace vseg
