// Sizing field (control space) from image edges [thesis eq. 4.5, eq. 5.1, 5.2 steps 1-4].
//
// Legend: S edge voxel (centre, mm), P any voxel, K gradation (K = 0: uniform), lfs(S) local
// feature size on the edges (lfs.hpp), T_avg desired mean edge length (mm), L_min minimal
// edge length (mm), N number of voxels.
//   h(P)  = min_{S in edges} [ K d(S, P) + lfs(S) ]                      (eq. 4.5)
//   h'(P) = h(P) T_avg / ((1/N) sum_v h(v)),   then h'' = max(h', L_min)   (eq. 5.1, 5.2)
//
// Computation of eq. 4.5 (sizing_field_eq45) by propagation of the minimising edge point:
// every voxel keeps a source S(P) and h(P) = K |S(P) - P| + lfs(S(P)) evaluated exactly;
// a label-correcting bucket queue (Dial's algorithm, re-queue on improvement) lets every
// voxel offer its source to its 26 neighbours until nothing improves. Error bound: every value is a true
// candidate of the minimum, so h(P) >= h_exact(P); at convergence h(P) <= h(Q) + K |PQ| for
// all 26-neighbours Q, hence h(P) <= lfs(S*) + K L26(S*, P) <= h_exact(P) + (rho - 1) K d(S*, P)
// with S* the exact minimiser, L26 the shortest 26-connected path length and
// rho = max L26/d over directions (1.128 on isotropic grids; returned in SizingStats),
// plus 1e-3 d(S*, P) / s_min from not propagating improvements below 1e-3 s_min.
// In practice the propagated source is the exact minimiser almost everywhere (tests compare
// with the brute-force minimum).
#pragma once
#include <cstdint>
#include <vector>

#include "volume/medial_axis.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct SizingStats {
  std::uint64_t pushes = 0;  // queue insertions of the propagation (a cost measure)
  double rho = 1;        // worst-case ratio L26 / d for this spacing (error bound above)
  double mean_raw = 0;   // (1/N) sum h, before normalisation (mm)
};

// Eq. 4.5 on the grid of `g`: edge_voxels #E linear indices, lfs #E values (mm), K >= 0.
// nearest_edge (optional, #voxels): the nearest edge voxel of every voxel (edt.hpp); it seeds
// every voxel with that candidate, so h(P) <= K D(P) + lfs(F(P)) holds exactly and fewer
// insertions are needed. Voxels get +inf when there are no edges. Slab-parallel over a fixed
// decomposition (sizing.cpp), so deterministic and independent of the number of threads.
Volume<float> sizing_field_eq45(const Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                const std::vector<float>& lfs, double K, SizingStats* stats = nullptr,
                                const std::vector<std::uint32_t>* nearest_edge = nullptr);

namespace detail {
// The bucket sort of the propagation, exposed for its test: v ascending (indices < 2^bits),
// tmp scratch; the same order as std::sort.
void sort_voxel_indices(std::vector<std::uint32_t>& v, std::vector<std::uint32_t>& tmp, int bits);
}  // namespace detail

// Eq. 5.1 normalisation to mean T_avg (skipped when T_avg <= 0), then clamp to >= L_min.
// Returns the mean before normalisation.
double normalize_sizing(Volume<float>& h, double T_avg, double L_min);

struct SizingParams {
  double K = 0.8;        // gradation of the field
  double T_avg = 50;     // mm, desired average edge length (<= 0: keep the relative field)
  double L_min = 1.5;    // mm, minimal edge length
  MedialAxisParams medial;
};

// The whole control-space stage, with its intermediate products (for figures and tests).
struct ControlSpace {
  Volume<float> edge_distance;          // D(P), mm, to the nearest edge voxel
  Volume<std::uint8_t> medial;          // medial-axis mask
  std::vector<std::uint32_t> edge_voxels;
  std::vector<float> lfs;               // #E, mm
  Volume<float> h_raw;                  // eq. 4.5, mm
  Volume<float> h;                      // normalised (eq. 5.1) and clamped to L_min
  SizingStats stats;
};

// edges: mask (non-zero = edge voxel). Throws Error when it has no edge voxel.
ControlSpace control_space(const Volume<std::uint8_t>& edges, const SizingParams& params);

}  // namespace vseg
