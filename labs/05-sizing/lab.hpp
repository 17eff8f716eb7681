// Lab 05: the sizing field of the thesis, from the edge distance transform to eq. 4.5 and
// eq. 5.1 (labs/05-sizing/README.md).
//
// Legend: S an edge voxel, P any voxel, positions in mm as index * spacing (the distances
// do not depend on the origin or the direction matrix), D(P) the distance from P to the
// nearest edge voxel (vseg::edt, lab 04), MA the medial-axis voxels, lfs(S) = d(S, MA),
// K the gradation, T_avg the desired mean edge length, L_min the minimal edge length.
#pragma once
#include <cstdint>
#include <vector>

#include "volume/volume.hpp"

namespace lab05 {

// Step 1: the medial axis as the local maxima of D: P is medial when it is not on the
// volume border, D(P) > r_min (mm) and D(P) >= D(Q) for all 26 neighbours Q.
vseg::Volume<std::uint8_t> medial_local_maxima(const vseg::Volume<float>& D, double r_min);

// Step 2: lfs(S) = min over medial voxels m of |S - m| (mm) for every edge voxel (linear
// indices); when there is no medial voxel, the length of the volume's diagonal,
// sqrt((nx sx)^2 + (ny sy)^2 + (nz sz)^2).
std::vector<float> local_feature_size(const vseg::Volume<std::uint8_t>& medial,
                                      const std::vector<std::uint32_t>& edge_voxels);

// Step 3: eq. 4.5 by brute force: h(P) = min_S [ K |S - P| + lfs(S) ] for every voxel P.
vseg::Volume<float> sizing_brute(const vseg::Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                 const std::vector<float>& lfs, double K);

// Step 4: eq. 4.5 by propagation: every voxel keeps a source edge voxel and offers it to its
// 26 neighbours, smallest h first, until nothing improves. Every value is a true candidate
// K |S - P| + lfs(S) of the minimum.
vseg::Volume<float> sizing_propagate(const vseg::Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                     const std::vector<float>& lfs, double K);

// Step 5: eq. 5.1, h'(P) = h(P) T_avg / mean(h) (skipped when T_avg <= 0), then
// h'' = max(h', L_min). Returns mean(h) before the normalisation.
double normalize_sizing(vseg::Volume<float>& h, double T_avg, double L_min);

}  // namespace lab05
