// KdTree: exact nearest, k-nearest and radius queries over a fixed 3-D point set.
// Module spatial (depends only on core): the point index for the pipeline's candidate filter
// (mesh/candidates), the mesher and the delaunay module.
//
// Layout (all flat arrays, 32-bit ids; the tree never stores a pointer):
//   nodes_[#nodes]   pre-order; the left child of internal node u is u + 1, the right child
//                    is nodes_[u].a. An internal node keeps lo >= the largest coordinate of
//                    its left subtree along its split axis and hi <= the smallest coordinate
//                    of its right subtree (floats rounded outwards), so the gap between the
//                    children is known to float precision and never overestimated.
//                    A leaf keeps [first, first + count) into the leaf-ordered arrays.
//   xyz_[3 * #P]     the points permuted into leaf order, packed x, y, z per point (a leaf
//                    scan reads one contiguous run of 24 bytes per point; SoA leaf arrays
//                    were no faster, see kdtree.cpp).
//   id_[#P]          id_[s] = caller's index of the point stored in slot s.
// Build: recursive median split (std::nth_element on (coordinate, id)) along the axis of
// widest extent of the points in the node, until a node holds <= leaf_size points:
// O(n log n) time, deterministic (does not depend on thread count).
//
// Distances are squared Euclidean, evaluated everywhere (tree, brute force) by the same
// expression sq_dist() = (dx*dx + dy*dy) + dz*dz in double, so tree and brute force agree
// bit for bit. Pruning uses a cell lower bound assembled from the same kind of rounded
// operations, which are monotone, so the bound never exceeds the computed distance of any
// point in the cell: the answers are exact, not approximate.
//
// TIE RULE (every query): neighbours are ordered by (squared distance, id) lexicographically.
//   nearest()  returns the smallest id among the points at the minimal distance;
//   knn()      returns the k smallest (d2, id) pairs, sorted by d2 then id;
//   radius()   returns every point with d2 <= r*r (inclusive), optionally sorted the same way.
// Integer grids and duplicated points therefore give the same answer on every run, every
// thread count, and the same as the brute-force twins at the end of this header.
//
// Batch queries (OpenMP): queries are first ordered by the leaf their position falls in
// (one cheap root-to-leaf descent each, then a counting sort by leaf), so consecutive
// queries answered by one thread touch the same part of the tree; results are written back
// in the caller's order and do not depend on the thread count.
//
// Limits: at most 2^32 - 2 points (NO_POINT = 2^32 - 1 is reserved). Coordinates must be
// finite (NaN input is rejected at build time with vseg::Error).
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/mesh.hpp"
#include "core/vec3.hpp"

namespace vseg {

using PointId = std::uint32_t;
inline constexpr PointId NO_POINT = ~PointId(0);

// One query answer: point id and squared distance to the query.
struct Neighbor {
  PointId id = NO_POINT;
  double d2 = std::numeric_limits<double>::infinity();
};
// The tie rule: (d2, id) lexicographic.
constexpr bool neighbor_less(const Neighbor& a, const Neighbor& b) {
  return a.d2 < b.d2 || (a.d2 == b.d2 && a.id < b.id);
}
constexpr bool operator==(const Neighbor& a, const Neighbor& b) {
  return a.id == b.id && a.d2 == b.d2;
}

// The single distance expression used by the tree and by the brute-force twins.
inline double sq_dist(double ax, double ay, double az, double bx, double by, double bz) {
  double dx = ax - bx, dy = ay - by, dz = az - bz;
  return (dx * dx + dy * dy) + dz * dz;
}

struct KdTreeOptions {
  // Maximal points per leaf; leaves hold between leaf_size/2 and leaf_size points.
  // 16: the smallest of the fastest in bench_kdtree's leaf-size sweep of random-order
  // nearest queries on uniform points (see kdtree.cpp; the figures are in
  // paper/measurements_from_code_comments.md).
  std::uint32_t leaf_size = 16;
};

class KdTree {
 public:
  KdTree() = default;  // the empty tree: every query answers "nothing"
  explicit KdTree(const Points& pts, KdTreeOptions opt = {});
  // x, y, z: arrays of n coordinates (mm); point i is (x[i], y[i], z[i]). Copied.
  KdTree(const double* x, const double* y, const double* z, std::size_t n,
         KdTreeOptions opt = {});

  std::size_t size() const { return id_.size(); }
  bool empty() const { return id_.empty(); }
  std::size_t num_nodes() const { return nodes_.size(); }
  std::uint32_t leaf_size() const { return leaf_size_; }
  // Coordinates of the point with caller's id `id` (kept for the mesher's filters).
  Vec3 point(PointId id) const;

  // Nearest point to q: {id, d2}; {NO_POINT, +inf} for an empty tree.
  Neighbor nearest(Vec3 q) const;
  // Nearest point to q whose id differs from `exclude` (e.g. q is itself a tree point);
  // {NO_POINT, +inf} when no other point exists.
  Neighbor nearest_excluding(Vec3 q, PointId exclude) const;
  // The min(k, size()) nearest points, sorted by (d2, id). `out` is overwritten.
  void knn(Vec3 q, std::uint32_t k, std::vector<Neighbor>& out) const;
  // Every point with d2 <= r*r; in tree order, or sorted by (d2, id) when `sorted`.
  // `out` is overwritten. r < 0 gives nothing.
  void radius(Vec3 q, double r, std::vector<Neighbor>& out, bool sorted = false) const;

  // ---- batch queries (OpenMP; `threads` <= 0 means the OpenMP default) ----
  // qx, qy, qz: m query coordinates. out: m answers in the caller's order.
  // exclude: null, or m ids (exclude[i] is skipped for query i; NO_POINT skips nothing).
  void nearest_batch(const double* qx, const double* qy, const double* qz, std::size_t m,
                     Neighbor* out, const PointId* exclude = nullptr, int threads = 0) const;
  // out: m * k answers, row i = query i sorted by (d2, id); rows padded with
  // {NO_POINT, +inf} when size() < k.
  void knn_batch(const double* qx, const double* qy, const double* qz, std::size_t m,
                 std::uint32_t k, Neighbor* out, int threads = 0) const;
  // CSR result: answers of query i are out[offsets[i] .. offsets[i+1]), sorted by (d2, id)
  // when `sorted`. offsets gets m + 1 entries.
  void radius_batch(const double* qx, const double* qy, const double* qz, std::size_t m,
                    double r, std::vector<std::uint64_t>& offsets, std::vector<Neighbor>& out,
                    bool sorted = false, int threads = 0) const;

  // The spatial order used by the batch queries: a permutation `order` of 0..m-1 such that
  // queries order[0], order[1], ... visit the tree's leaves in leaf (pre-)order; queries in
  // the same leaf keep their relative order. Exposed so callers (and the benchmark) can
  // reuse it.
  void spatial_order(const double* qx, const double* qy, const double* qz, std::size_t m,
                     std::vector<std::uint32_t>& order, int threads = 0) const;

  // Internal node / leaf record (public so tests and labs can inspect the tree).
  // 16 bytes: lo/hi are floats rounded outwards (lo up, hi down), which keeps every cell
  // bound conservative (the answers stay exact) at a third less memory traffic than doubles.
  struct Node {
    float lo = 0, hi = 0;   // internal: >= max of left subtree, <= min of right subtree on axis
    std::uint32_t a = 0;    // internal: index of the right child; leaf: first slot
    std::uint32_t b = 0;    // internal: split axis 0..2; leaf: LEAF | count
  };
  static constexpr std::uint32_t LEAF = 0x80000000u;
  // One descent step at internal node u (its left child is u + 1, its right child n.a):
  // the child on q's side of the split first, the other second, and the gap along the split
  // axis from q to the other child's cell (0 when q lies between the two cells' bounds).
  // Every search of the tree descends with it.
  struct Descent {
    std::uint32_t near, far;
    int axis;
    double gap;
  };
  static Descent descend(const Node& n, std::uint32_t u, double q0, double q1, double q2) {
    const int ax = int(n.b);
    const double qa = ax == 0 ? q0 : (ax == 1 ? q1 : q2);
    const double dlo = qa - double(n.lo), dhi = qa - double(n.hi);
    if (dlo + dhi < 0) return {u + 1, n.a, ax, dhi < 0 ? dhi : 0.0};  // q nearer the left child
    return {n.a, u + 1, ax, dlo > 0 ? dlo : 0.0};
  }
  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<PointId>& leaf_ids() const { return id_; }
  // The stored points in leaf order, packed x, y, z (slot s holds point leaf_ids()[s]), and
  // the slot of every caller's id: for algorithms that keep their own per-node or per-slot
  // state on the tree (mesh/candidates marks the points it has kept). A node covering
  // `count` slots from `first` has its left child over the first count / 2 of them.
  const std::vector<double>& leaf_xyz() const { return xyz_; }
  const std::vector<std::uint32_t>& id_slots() const { return slot_; }

 private:
  void build(const double* x, const double* y, const double* z, std::size_t n);
  std::uint32_t leaf_of(const double q[3]) const;
  template <bool Exclude>
  Neighbor nearest_impl(const double q[3], PointId exclude) const;
  void knn_impl(const double q[3], std::uint32_t k, Neighbor* best) const;
  void radius_impl(const double q[3], double r2, std::vector<Neighbor>& out) const;

  std::vector<Node> nodes_;
  std::vector<double> xyz_;      // 3 * #P, leaf order
  std::vector<PointId> id_;      // #P, leaf order -> caller's id
  std::vector<std::uint32_t> slot_;  // #P, caller's id -> slot (for point())
  double bmin_[3] = {0, 0, 0}, bmax_[3] = {0, 0, 0};  // bounding box of all points
  std::uint32_t leaf_size_ = 16;
};

// ---- brute-force twins: O(n) per query, the test oracles and the lab starting point ----
// Same distance expression and tie rule as KdTree.

inline Neighbor brute_nearest(const Points& p, Vec3 q, PointId exclude = NO_POINT) {
  Neighbor best;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (PointId(i) == exclude) continue;
    Neighbor c{PointId(i), sq_dist(p.x[i], p.y[i], p.z[i], q.x, q.y, q.z)};
    if (neighbor_less(c, best)) best = c;
  }
  return best;
}

inline std::vector<Neighbor> brute_knn(const Points& p, Vec3 q, std::uint32_t k) {
  std::vector<Neighbor> all(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    all[i] = {PointId(i), sq_dist(p.x[i], p.y[i], p.z[i], q.x, q.y, q.z)};
  std::sort(all.begin(), all.end(), neighbor_less);
  if (all.size() > k) all.resize(k);
  return all;
}

// Sorted by (d2, id).
inline std::vector<Neighbor> brute_radius(const Points& p, Vec3 q, double r) {
  std::vector<Neighbor> out;
  if (!(r >= 0)) return out;
  double r2 = r * r;
  for (std::size_t i = 0; i < p.size(); ++i) {
    double d2 = sq_dist(p.x[i], p.y[i], p.z[i], q.x, q.y, q.z);
    if (d2 <= r2) out.push_back({PointId(i), d2});
  }
  std::sort(out.begin(), out.end(), neighbor_less);
  return out;
}

}  // namespace vseg
