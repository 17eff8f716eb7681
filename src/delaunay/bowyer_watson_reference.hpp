// A plain Bowyer-Watson triangulation, written to be read: the oracle that Triangulation
// (triangulation.hpp) is tested against (tests/test_delaunay_reference.cpp).
//
// No spatial sort, no walk, no stamps, no prefetching, no threads: points are inserted in
// input order, the tets whose circumsphere contains the new point are found by testing
// every tet, and faces are matched through a std::map keyed by their sorted vertex triple.
// O(n^2) time: for tests of a few thousand points.
//
// It uses the same predicates and the same conflict rule as Triangulation (insphere with
// simulation of simplicity by input index; the hull closed by a ghost vertex, docs/
// tet_mesh.md), so its result is the same unique triangulation, exactly, also on
// degenerate input (grids, cospherical points). Of a group of equal points the one with
// the smallest index is inserted, the others are skipped.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"

namespace vseg {

// The finite tets, each as its four input indices in increasing order, sorted.
// Throws vseg::Error when the points are all coplanar (no 3-D tet). Coordinates must lie in
// the predicates' exact range (coordinate_in_exact_range, predicates.hpp); not checked.
std::vector<std::array<std::uint32_t, 4>> bowyer_watson_reference(const Points& points);

}  // namespace vseg
