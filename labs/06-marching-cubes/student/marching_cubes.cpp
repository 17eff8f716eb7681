// Lab 06, your file (labs/06-marching-cubes/README.md). Not allowed: the engine's
// surface/marching_cubes.hpp.
#include <limits>
#include <unordered_map>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"

namespace lab06 {

// Suggested: list the 6 faces with their 4 corners in counter-clockwise order seen from
// outside the cube (check with a cross product); for each case and face, walk the 4 face
// edges in that order, find the runs of inside corners, and add a directed segment from the
// crossing where the walk enters the run to the crossing where it leaves it. Chaining the
// segments (each crossing edge starts one segment and ends one) gives the loops. Check the
// orientation once on case 1 (only corner 0 inside: the normal must point towards (1,1,1)).
CaseTable build_case_table() { throw lab::NotImplemented("build_case_table"); }

// Per cube: the case, then for each table triangle the three edge vertices, created once per
// grid edge (a map from (grid point, axis) to the vertex id).
vseg::TriMesh marching_cubes_table(const vseg::Volume<float>& volume, float iso, const CaseTable& table) {
  (void)volume, (void)iso, (void)table;
  throw lab::NotImplemented("marching_cubes_table");
}

// Pad (origin moves to index (-1, -1, -1) of the input), then step 2.
vseg::TriMesh marching_cubes_table_closed(const vseg::Volume<float>& volume, float iso, const CaseTable& table) {
  (void)volume, (void)iso, (void)table;
  throw lab::NotImplemented("marching_cubes_table_closed");
}

}  // namespace lab06
