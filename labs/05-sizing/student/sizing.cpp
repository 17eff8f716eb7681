// Lab 05, your file (labs/05-sizing/README.md). Allowed: vseg::edt / vseg::edt_squared
// (volume/edt.hpp, lab 04). Not allowed: the engine's medial_axis, lfs and sizing headers.
#include <cmath>
#include <queue>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"
#include "volume/edt.hpp"

namespace lab05 {

// Compare D(P) with its 26 neighbours (skip the border voxels).
vseg::Volume<std::uint8_t> medial_local_maxima(const vseg::Volume<float>& D, double r_min) {
  (void)D, (void)r_min;
  throw lab::NotImplemented("medial_local_maxima");
}

// The thesis's "inverse distance transform propagating the value from the medial axis":
// the distance transform of the medial mask, read at the edge voxels.
std::vector<float> local_feature_size(const vseg::Volume<std::uint8_t>& medial,
                                      const std::vector<std::uint32_t>& edge_voxels) {
  (void)medial, (void)edge_voxels;
  throw lab::NotImplemented("local_feature_size");
}

// Two loops: O(#voxels x #edges). The slow twin of step 4.
vseg::Volume<float> sizing_brute(const vseg::Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                 const std::vector<float>& lfs, double K) {
  (void)g, (void)edge_voxels, (void)lfs, (void)K;
  throw lab::NotImplemented("sizing_brute");
}

// Dijkstra-like: h = lfs(S) and source = S at every edge voxel, all in a min-priority queue;
// pop the smallest, offer its source to each 26-neighbour Q (candidate K |S - Q| + lfs(S),
// the exact distance to the source, not the path length); push Q when it improves.
vseg::Volume<float> sizing_propagate(const vseg::Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                     const std::vector<float>& lfs, double K) {
  (void)g, (void)edge_voxels, (void)lfs, (void)K;
  throw lab::NotImplemented("sizing_propagate");
}

// The mean in double over every voxel; multiply in double, store float; clamp.
double normalize_sizing(vseg::Volume<float>& h, double T_avg, double L_min) {
  (void)h, (void)T_avg, (void)L_min;
  throw lab::NotImplemented("normalize_sizing");
}

}  // namespace lab05
