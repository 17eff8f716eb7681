// Agreement between two label volumes (a segmentation A against a reference B), per label:
//   precision P = |A_l ∩ B_l| / |A_l|,   recall R = |A_l ∩ B_l| / |B_l|,
//   F-measure F = 2 P R / (P + R) = 2 |A_l ∩ B_l| / (|A_l| + |B_l|)   (= Dice),
// as the thesis reports for its segmentations (§6.3).
#pragma once
#include <cstdint>
#include <vector>

#include "volume/volume.hpp"

namespace vseg {

struct LabelScore {
  std::int32_t label = 0;
  std::size_t in_a = 0, in_b = 0, both = 0;  // voxel counts
  double precision = 0, recall = 0, f_measure = 0;
};

// One row per label present in either volume, sorted by label. The grids must have the same
// dimensions (throws Error otherwise).
std::vector<LabelScore> label_scores(const Volume<std::int32_t>& a, const Volume<std::int32_t>& b);

// Relabels `a` so its labels best match `b` (each label of a mapped to the label of b it
// overlaps most), for unsupervised segmentations whose label numbers are arbitrary.
Volume<std::int32_t> match_labels(const Volume<std::int32_t>& a, const Volume<std::int32_t>& b);

}  // namespace vseg
