// Validators of a Triangulation (the oracles of tests/test_delaunay_*.cpp and `vseg delaunay
// --check`). Each returns a report; ok() is true when no check failed. Messages name the
// first few offending tets.
//
//   check_combinatorics  every live tet: corners 0..2 finite, no repeated corner; the
//                        neighbour across each face is live and points back
//                        (tet_adj[tet_adj[r]] == r) through the same vertex triple;
//                        vertex_tet[v] is a live tet with corner v.
//   check_orientation    every finite tet has orient3d > 0 (exact); every hull triangle
//                        has the interior strictly on its negative side.
//   check_delaunay       every face, both sides: the neighbour's opposite vertex is not in
//                        conflict with the tet (insphere with simulation of simplicity;
//                        for ghost tets the half-space rule), i.e. locally Delaunay in
//                        the perturbed sense, which implies globally Delaunay.
//   check_euler          V - E + F - T = 1 over the finite complex (a ball), and
//                        V_h - E_h + F_h = 2 over the hull (a sphere).
//   check_empty_spheres  brute force O(#T #V): no inserted vertex in conflict with any tet,
//                        no vertex strictly outside a hull triangle. Small inputs only.
#pragma once
#include <string>
#include <vector>

#include "delaunay/triangulation.hpp"

namespace vseg {

struct ValidationReport {
  std::vector<std::string> errors;  // at most a few per check
  std::size_t failures = 0;         // total failing items
  bool ok() const { return failures == 0; }
  std::string summary() const;
};

ValidationReport check_combinatorics(const Triangulation& tri);
ValidationReport check_orientation(const Triangulation& tri);
ValidationReport check_delaunay(const Triangulation& tri);
ValidationReport check_euler(const Triangulation& tri);
ValidationReport check_empty_spheres(const Triangulation& tri);
// All of the above except the brute-force check, concatenated.
ValidationReport validate(const Triangulation& tri);

}  // namespace vseg
