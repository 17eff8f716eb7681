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
  double coarse_diagonal = 0;  // c of sizing_field_eq45_coarse (mm); 0: full resolution
};

// Eq. 4.5 on the grid of `g`: edge_voxels #E linear indices, lfs #E values (mm), K >= 0.
// nearest_edge (optional, #voxels): the nearest edge voxel of every voxel (edt.hpp); it seeds
// every voxel with that candidate, so h(P) <= K D(P) + lfs(F(P)) holds exactly and fewer
// insertions are needed. Voxels get +inf when there are no edges. Slab-parallel over a fixed
// decomposition (sizing.cpp), so deterministic and independent of the number of threads.
Volume<float> sizing_field_eq45(const Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                const std::vector<float>& lfs, double K, SizingStats* stats = nullptr,
                                const std::vector<std::uint32_t>* nearest_edge = nullptr);
// The same with the nearest-edge map taken over and released once every voxel is seeded
// (4 bytes a voxel less during the propagation); same field.
Volume<float> sizing_field_eq45(const Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                const std::vector<float>& lfs, double K, std::vector<std::uint32_t>&& nearest_edge,
                                SizingStats* stats = nullptr);

// Eq. 4.5 from a coarse propagation (sizing_field_eq45_coarse). The coarse nodes are the
// voxels whose index is a multiple of f = (fx, fy, fz) on every axis, f_a = round(cell_mm /
// spacing_a) clamped to [1, n_a - 1], plus one node beyond the last voxel where n_a - 1 is
// not a multiple of f_a (so that the coarse cells cover the grid); c is the cell diagonal.
//   1. Seeds: every edge point S is offered to the 8 corners v of its coarse cell
//      (K |S - v| + lfs(S)), every node inside the grid its voxel's nearest edge voxel.
//   2. The propagation above on the coarse grid: every node v keeps a source src(v) and
//      H_c(v) = K |src(v) - v| + lfs(src(v)).
//   3. Every voxel P takes the smallest K |S - P| + lfs(S) over the candidates S: the
//      sources of the 8 corners of its coarse cell, its nearest edge voxel, and P itself
//      when it is an edge voxel (h(P) <= lfs(P) there).
// Error bound. Every value is a true candidate, so H(P) >= h(P) (exact minimum, float
// rounding aside). For the upper end let v be P's nearest cell corner (|v - P| <= c/2), S*
// the exact minimiser of v, u the corner of S*'s cell nearest to S* (|S* - u| <= c/2), rho_c
// the 26-path ratio of the coarse spacing. The seed and the coarse fixed point give
//   H_c(v) <= lfs(S*) + K |S* - u| + K rho_c |u - v| + t
//          <= h(v) + (rho_c - 1) K |S* - v| + (1 + rho_c) K c/2 + t,
// with h(v) <= h(P) + K c/2 (h is K-Lipschitz) and K |S* - v| = h(v) - lfs(S*) <= h(P) +
// K c/2 - lfs_min; P's candidate src(v) costs at most H_c(v) + K |v - P|, so
//   0 <= H(P) - h(P) <= (rho_c - 1)(h(P) - lfs_min) + (1 + rho_c) K c + t,
// t <= 1e-3 rho_c (|S* - v| + c/2): the improvements below 1e-3 s_min (coarse) that are not
// propagated, one per 26-step. The first term is the full-resolution bound's (a fraction of
// the distance to the edges); the second is the price of the coarse grid, a worst case: the
// candidates are the exact minimiser almost everywhere (tests: against the brute-force
// minimum and sizing_field_eq45). The nearest edge voxel among the candidates keeps
// h(P) <= K D(P) + lfs(F(P)) and, on the edges, h(S) <= lfs(S) exactly. Cost: the
// propagation on N / (fx fy fz) nodes plus about ten candidate evaluations per voxel.
// Deterministic and independent of the number of threads (stats->rho is rho_c).
// cell_mm <= 0 or below every spacing: f = 1, the propagation at full resolution.
struct CoarseSizingGrid {
  int factor[3] = {1, 1, 1};
  std::int64_t nodes[3] = {1, 1, 1};
  double diagonal = 0;  // c, mm
};
CoarseSizingGrid coarse_sizing_grid(const Grid& g, double cell_mm);
// The coarse cell of SizingParams::coarse_cell_mm < 0 (auto): L_min when the finest voxel
// spacing is at most L_min / 2, else 0 (full resolution). The mesher asks for no edge
// shorter than L_min, so nodes about L_min apart resolve every length it can use, and a
// voxel of half that or less leaves at least a factor 2 to gain on one axis (clinical CT,
// 0.48 x 0.48 x 0.75 mm at L_min 1.5: cells of 3 x 3 x 2 voxels, 18 times fewer nodes);
// coarser voxels keep the full-resolution field. On the Cranium CT resampled to
// 512 x 512 x 216 (edge mask of the pipeline, 2.49M edge voxels) against the full
// resolution: eq. 4.5 20.0 -> 2.9 s on 1 thread, mean |difference| 0.019 mm for a mean raw
// field of 17.3 mm, max 0.90 mm (load 3.6-4.7).
double auto_sizing_cell_mm(const Grid& g, double L_min);
Volume<float> sizing_field_eq45_coarse(const Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                       const std::vector<float>& lfs, double K, double cell_mm,
                                       SizingStats* stats = nullptr,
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
  // > 0: eq. 4.5 by sizing_field_eq45_coarse with coarse cells of about this size (mm);
  // 0: sizing_field_eq45 at full resolution; < 0: auto_sizing_cell_mm(grid, L_min) decides.
  double coarse_cell_mm = 0;
  MedialAxisParams medial;
  // false: control_space releases each intermediate volume once the next step no longer
  // needs it (edge_distance after the medial axis, medial after lfs) and moves h_raw into h,
  // so they come back empty, and eq. 4.5 releases the nearest-edge map once it has seeded
  // the voxels (the pipeline's memory at clinical sizes).
  bool keep_intermediates = true;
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
