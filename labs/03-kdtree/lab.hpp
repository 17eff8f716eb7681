// Lab 03: a kd-tree for exact nearest-neighbour queries (labs/03-kdtree/README.md).
//
// Distances and ties are the engine's (spatial/kdtree.hpp): squared distances by the one
// expression vseg::sq_dist = (dx*dx + dy*dy) + dz*dz, neighbours ordered by (d2, id)
// (vseg::neighbor_less), so your answers must equal the engine's and the brute-force twins'
// (vseg::brute_nearest, vseg::brute_knn) bit for bit.
#pragma once
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"
#include "spatial/kdtree.hpp"

namespace lab03 {

// The tree, in flat arrays (no pointers). Fill it as you like within this shape:
struct KdTree {
  struct Node {
    std::uint32_t left = 0, right = 0;  // internal: child node indices
    std::int32_t axis = -1;             // internal: 0, 1, 2; leaf: -1
    double split = 0;                   // internal: left points <= split <= right points on axis
    std::uint32_t first = 0, count = 0; // leaf: points slots [first, first + count)
  };
  std::vector<Node> nodes;           // nodes[0] is the root (when there are points)
  std::vector<std::uint32_t> ids;    // slot -> caller's point index (leaf order)
  std::vector<double> xyz;           // slot -> packed x, y, z (leaf order)
  std::uint32_t leaf_size = 16;
};

// Step 1: median split along the axis of widest extent until a node holds <= leaf_size points.
KdTree build_kdtree(const vseg::Points& points, std::uint32_t leaf_size = 16);

// Step 2: the nearest point ({id, d2}; {NO_POINT, +inf} for an empty tree), exact, tie rule.
vseg::Neighbor nearest(const KdTree& tree, vseg::Vec3 q);

// Step 3: the min(k, n) nearest points sorted by (d2, id).
std::vector<vseg::Neighbor> knn(const KdTree& tree, vseg::Vec3 q, std::uint32_t k);

// Step 4: an order of the m queries along a space-filling curve (Morton / Z-order on a
// 2^10 grid over their bounding box, ties by index): a permutation of 0 .. m-1.
std::vector<std::uint32_t> morton_order(const vseg::Points& queries);

}  // namespace lab03
