// Candidate points of the initial Delaunay triangulation (thesis Fig. 5.2a): a greedy
// thinning of the image's feature points by the sizing field.
//
// The rule, in this order:
//   1. the SUSAN corners, each kept when no already-kept point lies strictly within L_min;
//   2. the sub-voxel edge points, each kept when no already-kept point lies strictly within
//      r(p) = max(L_min, h(p)), h sampled at the voxel nearest p (index rounded half away
//      from zero, clamped to the grid); a NaN h gives L_min, an infinite h rejects p as soon
//      as anything is kept;
//   3. points of the image box (append_box_points): the points kept so far within L_min / 2
//      of a box face are moved onto it; then its 8 corners (voxel centres), always,
//      then lattice points on its faces, edges and in its interior at the sizing field's
//      density, so that the tets tessellate the whole box with sizes that follow h there
//      too (issue 13's covering).
// "Strictly within r" is sq_dist(p, q) < r * r, with sq_dist the kd-tree's distance
// expression (spatial/kdtree.hpp), which is also the old filter's norm2(q - p) bit for bit.
// The answer depends on the input order only, never on the thread count. Coordinates must
// be finite (the KdTree rejects NaN and infinities with vseg::Error).
#pragma once
#include <cstddef>

#include <vector>

#include "core/mesh.hpp"
#include "spatial/kdtree.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct CandidatePoints {
  Points points;  // corners kept, then edge points kept, then the box points
  std::size_t from_corners = 0, from_edges = 0, from_box = 0;
};

// The rule above on a static KdTree over all corners and edge points: every node carries a
// "holds a kept point" mark (a bit mask of kept slots in a leaf), and the query "is a kept
// point within r of p" is an early-exit descent that skips unmarked subtrees and subtrees
// whose cell lies at r or farther. The point that rejected the previous candidate is tried
// first (consecutive edge points are neighbours). O((C + E) log(C + E)) in practice.
CandidatePoints candidate_points(const Volume<float>& h, const Points& corners,
                                 const Points& edge_points, double L_min);

// The same rule with the KdTree over the corners and edge points built once, for callers
// that thin the same points by several fields (the growth to a vertex count, adapt.hpp,
// scales h per probe and trial): thin(h, L_min) == candidate_points(h, corners,
// edge_points, L_min), and the tree build is most of candidate_points' time.
class CandidateIndex {
 public:
  CandidateIndex(const Points& corners, const Points& edge_points);
  CandidatePoints thin(const Volume<float>& h, double L_min) const;
  // thin(scaled_sizing(h, s, L_min), L_min) (adapt.hpp), the scaled field read voxel by
  // voxel without building it: the growth's probes.
  CandidatePoints thin(const Volume<float>& h, double s, double L_min) const;
  // The tree over the corners, then the edge points (ids in that order).
  const KdTree& tree() const { return tree_; }

 private:
  CandidatePoints thin_impl(const Volume<float>& h, double s, bool scaled, double L_min) const;
  std::size_t nc_ = 0;  // the first nc_ points are the corners
  std::vector<double> x_, y_, z_;
  KdTree tree_;
};

// The pipeline's original filter, kept as the slow twin of candidate_points (tests, bench):
// kept points in a hash grid of cell max(L_min, 1e-3) mm, each query scanning the
// (2 ceil(r / cell) + 1)^3 cells around p, so its cost grows with (h / L_min)^3.
// Same rule and same output, except that h must be finite (the reach would overflow).
CandidatePoints candidate_points_grid(const Volume<float>& h, const Points& corners,
                                      const Points& edge_points, double L_min);

// Step 3 of the rule: first moves every point of c closer than L_min / 2 to a box face onto
// that face (index coordinate set to the face's), then appends the box's 8 corners, the feet on the box of the points
// of c within max(L_min, h) of a box face (on each near face, and on the edge of two near
// faces) where no point lies strictly within L_min and no box point strictly within
// max(L_min, h / 2), then, level by level from the box's largest extent down to 2 L_min
// (halving), the points of a lattice spanning the box (ceil(extent / s) equal steps per
// axis, so faces, edges and corners are on it) where the field matches the level
// (s <= h < 2 s; any h >= s at the coarsest) and no point of c lies strictly within
// max(L_min, h / 2). Adds their number to c.from_box.
void append_box_points(const Volume<float>& h, double L_min, CandidatePoints& c);

}  // namespace vseg
