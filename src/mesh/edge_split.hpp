// Isotropic edge splitting, the first step of the iterative adaptation
// [thesis 5.2 "Isotropic Edge Splitting", with the point creation along edges of ch. 4,
// eq. 4.1-4.3]. The kernels the adaptation loop calls, one mesh edge at a time or over all
// edges; the loop itself (insertion, iteration) lives elsewhere.
//
// Legend: A, B the endpoints of a mesh edge (mm); h the control space (SizingSampler,
// sizing_sampler.hpp); l_H the control length of eq. 4.1,
//   l_H(AB) = ||AB|| (1/h(A) + 1/h(B)) / 2.
//
// 1. split_edge: points along one edge (ch. 4, eq. 4.2, 4.3).
//    Recursive midpoint division: a (sub-)edge with l_H >= T is cut at its midpoint and
//    both halves are tested again, until the points Q_0 = A, Q_1, ..., Q_n = B satisfy
//      l_H(Q_i Q_{i+1}) < T          for every i                        (eq. 4.2)
//    (T < 1, default 0.1). With the running sum S_i = sum_{j=0..i} l_H(Q_j Q_{j+1}), the
//    k-th new point is Q_i for the smallest i with
//      S_i > k,   k = 1, 2, 3, ...                                      (eq. 4.3)
//    ("comparing the sum to the increasing values 2, 3, ..."). Q_i is the start of the
//    sub-edge on which the sum passes k, so the point lies at control length in (k - T, k]
//    from A: the subdivision fixes the precision (below T, in control units).
//    Edge cases, decided here:
//     - l_H(AB) <= 1: no sum exceeds 1, no point (what eq. 4.3 says: AB is short enough).
//     - The tail at B: eq. 4.3 alone puts a point wherever the sum passes k, even when B
//       follows a few hundredths later (l_H(AB) = 3.05 gives points near 1, 2 and 3); the
//       thesis leaves such points to the filter of step 2 (too close to the vertex B).
//       Here a point is emitted only while the control length from it to B is at least
//       min_tail (default 0.5, the filter's own threshold, FilterParams::min_control), so
//       the edge does the filter's work against its own endpoint and ends with a last
//       piece of control length >= min_tail: in a uniform field, round(l_H(AB)) - 1 points
//       (to the precision T). min_tail = 0 is the literal rule.
//     - A and B are never returned (with the depth guard below a first sub-edge can carry
//       a sum above 1 by itself).
//     - Depth guard: a sub-edge at recursion depth max_depth (its length ||AB|| / 2^depth)
//       is kept whole even if l_H >= T, so the work per edge is at most 2^max_depth
//       sub-edges; with h >= h_floor this happens only for fields far finer than any voxel.
//       A sub-edge that stops on the guard and carries several thresholds gives one point.
//
// 2. edge_crossings: where AB crosses the detected edge surface (5.2, step 1, "find all
//    intersection points P_i of the edge and image edges").
//    The voxels AB passes through are walked in index space (3-D DDA, Amanatides & Woo:
//    every voxel whose box [i - 1/2, i + 1/2] x ... the segment meets, in order from A).
//    Consecutive edge voxels on that walk form a run; a run is cut where the unit normals
//    of two successive edge voxels differ by more than same_surface_deg (two facing
//    surfaces of a thin structure are two runs). One crossing per run:
//     - the run's representative is its edge voxel whose sub-voxel position p lies nearest
//       the line AB (the first on ties); n its unit normal;
//     - angle test: the image edge is a surface in 3-D, so the angle of the thesis between
//       "the tetrahedron edge and the image edge" is the angle between AB and the surface's
//       tangent plane, theta = 90 deg - angle(AB, n), sin(theta) = |u . n| with u = AB/|AB|.
//       It is 90 deg for an edge through the surface, 0 for one lying in it; the crossing
//       of a nearly tangent edge is ill-conditioned (its position moves by dp / sin(theta)
//       for a surface shift dp) and splitting there over-partitions the mesh along the
//       surface. The run is skipped when theta < alpha (default 10 deg: the thesis's "only
//       if the angle is greater than a given threshold alpha");
//     - the crossing is the intersection of AB with the plane through p of normal n,
//       t = n . (p - A) / n . (B - A), X = A + t (B - A), when it falls within the run's
//       reach: t inside the part of AB that passes through the run's voxels, widened by
//       half the smallest voxel spacing on each side (the plane is a local model of the
//       surface, trusted where it was measured); else the projection of p onto AB, clamped
//       to that part (the sub-voxel position, not the voxel centre: it is the detector's
//       estimate of the surface, the centre is up to half a voxel off);
//     - crossings closer than min_gap_mm to A, to B or to the previously kept crossing, or
//       not beyond the previous one along AB, are dropped (a vertex already on the
//       surface, usually an endpoint of AB, yields a crossing at itself).
//
// 3. split_mesh_edge / split_mesh_edges: A P_1, P_1 P_2, ..., P_n B, each sub-edge divided
//    by split_edge; the points in order from A, crossings flagged. The batch version
//    runs over many edges with OpenMP, in fixed chunks concatenated in edge order: the
//    output does not depend on the thread count.
//
// 4. filter_new_points: 5.2 step 2, "discard vertices too close to any other point
//    respecting the control space metric". Candidates are visited in their given order
//    (split_mesh_edges' order: by edge, from A); candidate p is discarded when an existing
//    vertex or an already kept candidate q satisfies
//      ||pq|| < L_min   or   l_H(pq) < min_control                  (eq. 4.1)
//    and kept otherwise (greedy). min_control = 0.5 (default): edges come out near unit
//    control length, and a point closer than half of that to another would make an edge
//    of less than half the prescribed size; points spaced ~1 along one edge, or on two
//    edges of a common vertex at angles down to ~30 deg, are kept. L_min (mm) is the
//    thesis's minimal edge length (5.2: "minimal length of edges that will arise"; where
//    h is small near edges it is the binding one).
//    Queries: l_H(pq) < c needs ||pq|| < 2c / (1/h(p) + 1/h(q)) <= 2c / (1/h(p) + 1/h_max),
//    so a radius query of max(L_min, 2c / (1/h(p) + 1/h_max)) (KdTree, inclusive) finds
//    every q that can be too close; each is then tested exactly. Existing vertices are
//    tested in parallel (independent of the order); the greedy pass over candidates is
//    sequential, on a KdTree over all candidates with a "kept" flag.
#pragma once
#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/mesh.hpp"
#include "core/vec3.hpp"
#include "delaunay/triangulation.hpp"
#include "mesh/sizing_sampler.hpp"
#include "spatial/kdtree.hpp"
#include "volume/canny3d.hpp"

namespace vseg {

struct SplitParams {
  double T = 0.1;         // eq. 4.2 threshold on the control length of sub-edges, 0 < T < 1
  double min_tail = 0.5;  // control length kept between the last point and B (0: literal eq. 4.3)
  int max_depth = 20;     // recursion guard, 1..30
};

// Eq. 4.2-4.3: appends the new interior points of AB to `out`, in order from A. Throws Error
// for parameters out of range.
void split_edge(const SizingSampler& h, Vec3 a, Vec3 b, const SplitParams& params, std::vector<Vec3>& out);
std::vector<Vec3> split_edge(const SizingSampler& h, Vec3 a, Vec3 b, const SplitParams& params = {});

// The detected edge surface as the crossing search reads it: a view of a CannyResult (which
// must outlive it; its voxel list sorted, as canny_3d and tissue_edges produce it).
class ImageEdges {
 public:
  explicit ImageEdges(const CannyResult& edges);
  const Grid& grid() const { return edges_->edges; }
  // Index into the CannyResult's per-edge arrays of voxel n, or -1 if n is not an edge voxel
  // (not in the voxel list, or in it but not marked in the mask). O(1): a bit per voxel for
  // "in the list" and the list position of every 64-voxel word's first voxel, plus the
  // popcount of the word's lower bits (a list with repeated voxels falls back to
  // edge_of_voxel_search).
  std::int64_t edge_of_voxel(std::size_t n) const {
    if (n >= size_) return -1;
    if (bits_.empty()) return edge_of_voxel_search(n);
    const std::uint64_t w = bits_[n >> 6], bit = std::uint64_t(1) << (n & 63);
    if (!(w & bit) || edges_->edges.data[n] == 0) return -1;
    return std::int64_t(rank_[n >> 6]) + std::int64_t(__builtin_popcountll(w & (bit - 1)));
  }
  // The same by binary search in the voxel list (the slow twin, and the fallback).
  std::int64_t edge_of_voxel_search(std::size_t n) const;
  Vec3 position(std::size_t e) const { return edges_->position[e]; }
  Vec3 normal(std::size_t e) const { return edges_->normal[e]; }
  // The first of CannyResult::creases in voxel n (the voxel its index rounds to), or -1.
  std::int64_t crease_of_voxel(std::size_t n) const {
    if (crease_bits_.empty() || n >= size_ || !(crease_bits_[n >> 6] >> (n & 63) & 1)) return -1;
    const auto it = std::lower_bound(crease_voxel_.begin(), crease_voxel_.end(), std::pair<std::size_t, std::uint32_t>{n, 0});
    return std::int64_t(it->second);
  }
  Vec3 crease(std::size_t c) const { return edges_->creases[c]; }

 private:
  const CannyResult* edges_;
  std::vector<std::uint64_t> crease_bits_;                           // bit n: a crease point in voxel n
  std::vector<std::pair<std::size_t, std::uint32_t>> crease_voxel_;  // (voxel, crease point), sorted
  std::size_t size_ = 0;              // voxels of the mask
  std::vector<std::uint64_t> bits_;   // bit n: voxel n is in the voxel list (empty: fallback)
  std::vector<std::uint32_t> rank_;   // list entries below the word's first voxel
};

struct CrossingParams {
  double alpha_deg = 10;         // minimal angle between AB and the surface's tangent plane
  double same_surface_deg = 60;  // successive edge voxels whose normals differ more start a new run
  double min_gap_mm = 1.5;       // to A, B and the previous crossing (the default L_min)
};

// One voxel the walk met: linear voxel index and the segment parameters [t0, t1]
// (t in [0, 1] from A to B) of the part of AB inside that voxel. Exposed for the tests.
struct WalkVoxel {
  std::size_t voxel;
  double t0, t1;
};
// The voxels AB passes through, in order from A (3-D DDA in index space; the part of AB
// outside the grid is not walked).
std::vector<WalkVoxel> walk_voxels(const Grid& g, Vec3 a, Vec3 b);

// The crossings P_1 .. P_n of AB with the edge surface, in order from A (see above).
std::vector<Vec3> edge_crossings(const ImageEdges& edges, Vec3 a, Vec3 b, const CrossingParams& params = {});

struct EdgeSplitParams {
  SplitParams split;
  CrossingParams crossing;
};

struct SplitPoints {
  Points points;                       // new points
  std::vector<std::uint8_t> crossing;  // 1: a crossing P_i with the edge surface, 0: from eq. 4.3
  std::vector<std::uint32_t> edge;     // index of the mesh edge that made it (single edge: 0)
};

// Step 1 for one edge: crossings, then every sub-edge split by eq. 4.2-4.3; points in order
// from A. edges == nullptr: no crossings (plain isotropic splitting of AB).
SplitPoints split_mesh_edge(const SizingSampler& h, const ImageEdges* edges, Vec3 a, Vec3 b,
                            const EdgeSplitParams& params = {});

// Step 1 for many edges: xyz packed coordinates (3 per vertex, as Triangulation::xyz),
// edge_list pairs of vertex ids (as Triangulation::edges()). Output ordered by edge, then
// from the edge's first vertex. OpenMP (threads <= 0: the default); deterministic.
SplitPoints split_mesh_edges(const double* xyz, const std::vector<std::pair<VertexId, VertexId>>& edge_list,
                             const SizingSampler& h, const ImageEdges* edges, const EdgeSplitParams& params = {},
                             int threads = 0);

struct FilterParams {
  double min_control = 0.5;  // p is too close to q when l_H(pq) < min_control ...
  double L_min = 1.5;        // ... or ||pq|| < L_min (mm)
};

// Step 2: the indices of the kept candidates, increasing. existing: a KdTree over the
// current vertices (may be empty). OpenMP for the test against existing vertices;
// deterministic.
std::vector<std::uint32_t> filter_new_points(const Points& candidates, const KdTree& existing,
                                             const SizingSampler& h, const FilterParams& params = {},
                                             int threads = 0);

}  // namespace vseg
