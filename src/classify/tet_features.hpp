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
#include <string>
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

namespace vseg {

// Optional features (§5.3: "Others may cover image texture/shape properties and spatial
// configuration of adjacent tetrahedra"), per tet, all dimensionless or in intensity units:
//
//   ring (the tet's 1-ring over shared faces, Fig. 5.5c):  the count-weighted mean and
//        standard deviation of the voxels of the tet and its face neighbours, pooled exactly
//        from their counts, means and variances;
//   glcm (gray-level co-occurrence, Haralick): intensities quantised to `levels` levels over
//        [lo, hi] (clamped); over the voxel pairs (v, v + e_a), a = x, y, z, whose both voxels
//        lie in the tet, counted in both orders, p(i, j) the normalised counts:
//          contrast    = sum p(i, j) (i - j)^2
//          homogeneity = sum p(i, j) / (1 + |i - j|)
//        (a tet without such a pair: contrast 0, homogeneity 1, as a constant patch);
//   lbp (3-D local binary pattern, rotation invariant): for each voxel of the tet the number
//        of its six face neighbours in the image (clamped at the border) whose value is >= its
//        own, 0..6; the histogram of that number over the tet's voxels, normalised (7 bins;
//        a tet without voxels gets the histogram of a constant patch, all in bin 6).
struct TextureOptions {
  bool ring = false, glcm = false, lbp = false;
  int levels = 16;
  double lo = 0, hi = 0;  // quantisation range; lo >= hi: the 1st and 99th percentile of the voxels
};

struct TetTexture {
  int d = 0;                        // features per tet
  std::vector<std::string> names;   // d
  std::vector<double> x;            // #T * d, row-major
};

// adjacency: 4 #T neighbours (TetAdjacency::neighbor layout, -1 on the hull), needed for ring.
TetTexture tet_texture(const TetFeatures& f, const TetVoxels& tv, const Volume<float>& image,
                       const std::int32_t* adjacency, const TextureOptions& options);

}  // namespace vseg
