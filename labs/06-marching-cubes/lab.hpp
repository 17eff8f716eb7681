// Lab 06: marching cubes with a case table, and closing the surface at the border
// (labs/06-marching-cubes/README.md).
//
// Cube numbering (index space, the cube with lowest corner (i, j, k)):
//   corner c in 0..7 sits at (i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
//   edge e in 0..11 joins kEdgeCorners[e][0] -> kEdgeCorners[e][1] (always the lower
//   corner first): edges 0-3 along x, 4-7 along y, 8-11 along z.
// Inside is v > iso (NaN is outside). Case number = sum over inside corners of 2^c.
// A vertex on a grid edge from a (lower index) to b: t = double(iso - a) / double(b - a),
// clamped to [1e-3, 1 - 1e-3] (the engine's rule: no two vertices on one grid point), at
// p_a + t (p_b - p_a) in index space, then Grid::index_to_world.
// Triangles: counter-clockwise seen from outside (their normal points from inside to outside).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"
#include "volume/volume.hpp"

namespace lab06 {

inline constexpr int kEdgeCorners[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7},  // along x
                                            {0, 2}, {1, 3}, {4, 6}, {5, 7},  // along y
                                            {0, 4}, {1, 5}, {2, 6}, {3, 7}}; // along z

// The case table: for every case, its triangles as triples of cube edges.
struct CaseTable {
  std::array<std::vector<std::array<std::uint8_t, 3>>, 256> triangles;
};

// Step 1: the table, derived (not typed in): on each face of the cube, every run of inside
// corners along the face's boundary is cut off by one segment between its two crossing edges
// (so inside corners diagonal on a face are never joined: the "separate inside" rule, which
// depends only on the face, so two cubes sharing it agree); the segments chain into closed
// loops around the cube; each loop is fan-triangulated.
CaseTable build_case_table();

// Step 2: the iso-surface of the whole grid with the table; one vertex per crossed grid edge,
// shared by every cube around that edge (a welded mesh). Vertices in world mm.
vseg::TriMesh marching_cubes_table(const vseg::Volume<float>& volume, float iso, const CaseTable& table);

// Step 3: the same with the volume surrounded by one layer of outside voxels
// (std::numeric_limits<float>::lowest()), so objects cut by the border give closed surfaces
// capped at the border voxels' centres.
vseg::TriMesh marching_cubes_table_closed(const vseg::Volume<float>& volume, float iso, const CaseTable& table);

}  // namespace lab06
