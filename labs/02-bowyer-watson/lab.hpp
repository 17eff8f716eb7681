// Lab 02: Bowyer-Watson in 3-D, naive and with a walk (labs/02-bowyer-watson/README.md).
//
// Both functions return the Delaunay tets of the input points, each as its four input
// indices in increasing order, the list sorted: the format of the engine's
// vseg::bowyer_watson_reference, so the results compare with == .
// Input: points in general position (no five cospherical, no four coplanar), inside the
// predicates' exact range. Use the engine's exact predicates vseg::orient3d and
// vseg::insphere (delaunay/predicates.hpp; lab 01 wrote them).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"

namespace lab02 {

using Tet = std::array<std::uint32_t, 4>;

// Step 1-2: a super tetrahedron around the points; for each point, the cavity = every live
// tet whose circumsphere contains it (all tets tested), its boundary faces = the cavity
// faces seen once (a std::map keyed by the sorted vertex triple), one new tet per boundary
// face; at the end the tets with a super vertex are dropped. O(n^2).
std::vector<Tet> delaunay_naive(const vseg::Points& points);

struct WalkStats {
  std::uint64_t walk_steps = 0;       // tets visited by the walks (all insertions)
  std::uint64_t insphere_tests = 0;   // insphere calls of the cavity searches
  std::uint64_t cavity_tets = 0;      // tets removed
};

// Steps 3-4: the same tets, with neighbours kept per tet face: locate the point by a
// visibility walk from the last created tet, grow the cavity breadth-first from the tet
// found (only neighbours are tested), link the new tets to the outside and to each other.
// order: the insertion order (a permutation of the input indices); nullptr = input order.
std::vector<Tet> delaunay_walk(const vseg::Points& points, const std::vector<std::uint32_t>* order = nullptr,
                               WalkStats* stats = nullptr);

}  // namespace lab02
