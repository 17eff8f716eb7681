// Agglomerative merging of tet regions [thesis §5.3, eq. 5.2, 5.3].
//
// Regions. The classified tets (classify/tet_classify.hpp) are grouped into regions: the
// connected components (across shared faces) of tets of one class. A region is
// unclassified when it is a single small tet (classify/tet_features.hpp: fewer voxel centres
// than the feature threshold), a single mixed tet (one that straddles a tissue boundary, by
// the spread of its voxels: classify/tet_classify.hpp), or holds fewer than
// min_region_voxels voxels; small and mixed tets never join a component, they stay single.
// A mixed tet's mean lies between those of the tissues it holds, in proportion: it joins the
// adjacent segment of closest mean (largest S_mu), which is the tissue filling most of it
// when the two neighbours are the two tissues. With its voxel values (TetValues), a single
// unclassified tet joins the adjacent segment that fits its voxels best instead: the least
// mean absolute deviation of its voxels from the segment's mean (an L1 fit: a tet of three
// soft-tissue voxels and two of bright cortex goes to the soft tissue even when its mean is
// nearer a bone segment's, whose mean the blur of a thin cortical table lowers). Each region keeps its voxel count N, mean mu and
// variance s^2 (population variance of its voxels, pooled exactly from the tets' counts,
// means and variances by Chan's formula; a tet with no voxel centre weighs its volume in
// voxels so that it still has a weight).
//
// Similarity of adjacent regions i, j (eq. 5.3, with s^2 the variances):
//   S_mu(i, j)    = exp(-|mu_i - mu_j|^2 / (2 rho^2))
//   S_sigma(i, j) = s_i^2 s_j^2 / s_ij^4          (s_ij^2: the variance of i u j)
// and the merging criterion (eq. 5.2), weighted by the regions' sizes:
//   C(i, j) = (N_i + N_j) / (N_i N_j) S_mu(i, j)
// INTERPRETATION: the thesis names both measures "basic similarity measures" that "serve as
// a merging criterion", with the toolkit's two thresholds (0.1 for the mean, 0.8 for the
// variance); here S_mu ranks the pairs (eq. 5.2's S) and the thresholds gate the merging of
// classified regions: S_mu >= min_s_mu and S_sigma >= min_s_sigma. (A region of zero
// variance, e.g. one voxel, passes the variance gate only with another region of zero
// variance.)
//
// The merging, always the pair of largest C first (a priority queue):
//   1. every unclassified region joins the adjacent classified region of closest mean ("to
//      assign nonclassified, small tetrahedra into already known segments"; the pair of
//      smallest |mu_i - mu_j| first, ties by the smaller ids; not by C, whose size factor
//      would send it to its smallest neighbour whatever the means; mu_j is the segment's
//      mean before step 1, of its own classified tets: the straddling tets it takes in do
//      not move the mean the next ones are judged against); an unclassified
//      region with only unclassified neighbours waits until one of them has joined a
//      segment. Unclassified regions with no classified region reachable (a mesh of small
//      tets only) become classified.
//   2. adjacent classified regions merge while the gates pass, until `regions` remain
//      (regions > 0) or, with regions = 0, until the stop criterion: the pair to merge next
//      has C_t with C_{t-1} / C_t > stop_ratio (a jump: the last merges were of alike
//      regions, the next would not be), which is then not merged.
//   3. with regions > 0, when no pair passes the gates and more than `regions` remain: the
//      smallest region joins its adjacent region of closest mean (ties: the smaller id),
//      repeatedly, until the count. INTERPRETATION: a requested count is the thesis's
//      "required number of segments"; the gates judge which pairs are alike, but a region
//      that passes them with no neighbour (typically a few voxels of low variance inside a
//      large region of high variance, which the variance gate rejects) must still go
//      somewhere. Smallest first is C's own order (its size factor 1/N_i + 1/N_j is
//      dominated by the smaller region); the closest mean picks the neighbour, as in step 1.
// Queue entries whose regions changed since they were queued are re-evaluated when they
// reach the top and queued again with their current C; in step 2 every merge also queues
// the merged region's pairs anew. Ties of C are broken by the smaller region ids, so the
// order is deterministic.
//
// Output regions are numbered 0..R-1 by increasing mean (ties: smaller voxel count, then
// first tet).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "classify/tet_features.hpp"
#include "cluster/graph_builders.hpp"
#include "io/json.hpp"

namespace vseg {

struct MergeParams {
  double rho = 500;                     // eq. 5.3 (intensity units)
  double min_s_mu = 0.1;                // gate of step 2
  double min_s_sigma = 0.8;             // gate of step 2
  double stop_ratio = 2.5;              // step 2 stop criterion (regions = 0)
  std::size_t regions = 0;              // requested count; 0: the stop criterion
  std::uint32_t min_region_voxels = 8;  // smaller components are unclassified
  Json to_json() const;
};

struct MergeResult {
  std::vector<std::int32_t> region;  // #T: 0..R-1 by increasing mean
  std::vector<double> mean, variance, voxels;  // R: of each region's voxels (voxels: N)
  std::vector<std::int32_t> majority_class;     // R: the class holding most of its voxels
  std::size_t initial_regions = 0, unclassified = 0;
  std::size_t merges_unclassified = 0, merges_classified = 0;
  std::size_t merges_ungated = 0;  // of merges_classified: step 3's
  std::vector<double> merge_c;  // C of each step-2 and step-3 merge, in order
  // "count", "ratio", "gates" (no pair passes, regions = 0), "single region", "no adjacent
  // pair" (step 3 could not reach the count: the regions left touch no other)
  std::string stop;
  double seconds = 0;
  std::size_t num_regions() const { return mean.size(); }
  Json report() const;
};

// cls: #T class ids >= 0 (tet_classify); graph: the tet face graph (its edges are the
// adjacency); mixed (optional, #T): tets that straddle a boundary (TetClassification::mixed),
// unclassified like the small ones. Throws Error on size mismatches or a negative class.
// The voxel values of some tets (CSR over all tets: tet t's values are value[begin[t] ..
// begin[t + 1]), empty ranges allowed), for step 1's L1 fit of unclassified single tets.
struct TetValues {
  std::vector<std::uint64_t> begin;  // #T + 1
  std::vector<float> value;
};

MergeResult merge_regions(const TetFeatures& features, const cluster::PairedGraph& graph,
                          const std::vector<std::int32_t>& cls, const MergeParams& params,
                          const std::vector<std::uint8_t>* mixed = nullptr, const TetValues* values = nullptr);

// The statistics of a union (Chan et al.): for tests and callers that pool regions.
struct Moments {
  double n = 0, mean = 0, m2 = 0;  // m2 = n * variance
  double variance() const { return n > 0 ? m2 / n : 0; }
};
Moments pool(const Moments& a, const Moments& b);
double merge_criterion(const Moments& a, const Moments& b, double rho);  // eq. 5.2 with S_mu
double s_sigma(const Moments& a, const Moments& b);                       // eq. 5.3

}  // namespace vseg
