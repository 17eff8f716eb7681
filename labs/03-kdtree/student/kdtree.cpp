// Lab 03, your file (labs/03-kdtree/README.md). Use vseg::sq_dist and vseg::neighbor_less
// (spatial/kdtree.hpp) for distances and ties; not the engine's KdTree.
#include <algorithm>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"

namespace lab03 {

// Suggested: an array of point indices; recursively, for the range [begin, end): if it has
// <= leaf_size points make a leaf (copy its points into ids / xyz in this order), else find
// the axis of widest extent, std::nth_element at the middle by (coordinate, index), split
// = the middle point's coordinate, recurse left [begin, mid) and right [mid, end).
KdTree build_kdtree(const vseg::Points& points, std::uint32_t leaf_size) {
  (void)points, (void)leaf_size;
  throw lab::NotImplemented("build_kdtree");
}

// Descend to q's side first; visit the other child only if (q[axis] - split)^2 does not
// exceed the best d2 so far (not "is below": an equal distance can still win on the id).
vseg::Neighbor nearest(const KdTree& tree, vseg::Vec3 q) {
  (void)tree, (void)q;
  throw lab::NotImplemented("nearest");
}

// As nearest, keeping the k best in a max-heap ordered by neighbor_less.
std::vector<vseg::Neighbor> knn(const KdTree& tree, vseg::Vec3 q, std::uint32_t k) {
  (void)tree, (void)q, (void)k;
  throw lab::NotImplemented("knn");
}

// Quantise each coordinate to 10 bits over the bounding box, interleave the bits
// (x bit b -> bit 3b, y -> 3b + 1, z -> 3b + 2), sort the indices by (code, index).
std::vector<std::uint32_t> morton_order(const vseg::Points& queries) {
  (void)queries;
  throw lab::NotImplemented("morton_order");
}

}  // namespace lab03
