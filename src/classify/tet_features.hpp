// Per-tet features for the mesh segmentation [thesis §5.3, "Feature Extraction"]: the
// statistics of the voxel values whose centres lie in each tet.
//
// The voxels of a tet come from the exact rasterisation (mesh/rasterize.hpp), which gives
// every voxel centre of the box to exactly one tet, so the features of a mesh partition the
// image: the counts sum to the number of voxels and the count-weighted means to the image's
// sum. For tet t with voxel values v_1 .. v_n (n = count[t]):
//   mean      mu   = (1/n) sum v_i
//   variance  s^2  = (1/n) sum (v_i - mu)^2      (population variance, 0 when n <= 1)
//   min, max
// accumulated by Welford's update (mu_k = mu_{k-1} + (v_k - mu_{k-1}) / k,
// M_k = M_{k-1} + (v_k - mu_{k-1}) (v_k - mu_k), s^2 = M_n / n), which keeps the variance
// of a tet of large, nearly equal values accurate (the two-sum formula cancels there).
//
// Small tets. "The feature extraction is problematic if a tetrahedron is relatively small,
// just a few voxels are available" (§5.3). A tet with fewer than `small_voxels` voxel
// centres is flagged small; one with none gets the trilinear sample of the image at its
// centroid as mean, min and max (variance 0), so that every tet has a feature. The
// classifier gives small tets no say in the clusters (their weight is their count) and the
// agglomerative merging (classify/merge.hpp) assigns them to a neighbouring segment.
//
// volume_voxels[t] is the tet's volume in voxel units (|tet| / (sx sy sz)), the continuous
// counterpart of the count, used where a weight must not vanish for a tet with no centre.
//
// Cost: one pass over the rasterisation's voxel list (one random read of the image per
// voxel); OpenMP over tets, each tet's sums in voxel order, so the result is the same for any
// thread count.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"
#include "mesh/rasterize.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct TetFeatures {
  std::vector<std::uint32_t> count;    // voxel centres in the tet
  std::vector<double> mean, variance;  // of their values (see above)
  std::vector<double> min, max;
  std::vector<double> volume_voxels;   // tet volume / voxel volume
  std::vector<std::uint8_t> small;     // 1 where count < small_voxels
  std::size_t num_small = 0;
  std::size_t num_empty = 0;           // tets with no voxel centre (trilinear sample)
  double voxel_volume_mm3 = 1;         // of the image grid
  std::size_t num_tets() const { return count.size(); }
};

// image: on the grid the rasterisation `tv` was made for (dims must match; throws Error
// otherwise); mesh: the rasterised mesh (for centroids and volumes). small_voxels >= 1.
TetFeatures tet_features(const TetVoxels& tv, const Volume<float>& image, const TetMesh& mesh,
                         std::uint32_t small_voxels = 1);

// Trilinear interpolation of `image` at world point p in index space, clamped to the grid
// (outside: the nearest border value extended), exact at voxel centres.
double sample_trilinear(const Volume<float>& image, Vec3 p);

}  // namespace vseg
