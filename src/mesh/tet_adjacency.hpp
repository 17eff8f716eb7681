// Face adjacency of a tetrahedral mesh: for every tet its four neighbours across its faces.
//
// Face i of tet t is the triangle opposite corner i. For a positively oriented tet
// (core/mesh.hpp: orient3d(p0, p1, p2, p3) > 0) the corner orders in kTetFace are
// counter-clockwise seen from outside the tet, so their right-hand-rule normals point out:
//     face 0: (1, 2, 3)   face 1: (0, 3, 2)   face 2: (0, 1, 3)   face 3: (0, 2, 1).
// (Check on the unit tet 0, e1, e2, e3: (e2 - e1) x (e3 - e1) = (1, 1, 1) points away from
// corner 0; e2 x e1 = -e3 points away from corner 3.)
//
// neighbor[4 t + i] is the tet across face i of t, or -1 when that face lies on the mesh hull
// (for a mesh tessellating the image box: on the box). The classifier builds its tet graph
// from it (thesis Fig. 5.5a, tetrahedra adjacency); region_surface.hpp walks around edges
// with it.
//
// Construction, O(#T + #V): every face is filed under its largest vertex id (a counting sort
// of the 4 #T faces into #V buckets, each entry carrying the face's other two vertex ids),
// and within a bucket the two sides of each triangle are matched by those ids in a small
// hash table local to the bucket (so the result does not depend on the order of its
// entries). A bucket holds 4 #T / #V faces on average (~27 for a Delaunay mesh), so its
// table stays in L1. The largest id because Triangulation::canonicalize orders tets by their
// largest vertex: for its meshes the buckets are filled, and the neighbours written, nearly
// in memory order. The passes split the vertex range among the OpenMP threads; the result
// depends only on the mesh (not on the thread count or schedule).
//
// The mesh must be conforming: a triangle is a face of one or two tets, and two tets sharing
// it lie on opposite sides (they list it with opposite orientations). Otherwise, and for a
// vertex id out of range, tet_adjacency throws vseg::Error naming the face.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"
#include "core/uninit_vector.hpp"

namespace vseg {

// Corner indices of face i of a tet, outward orientation (see above).
inline constexpr int kTetFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

struct TetAdjacency {
  UninitVector<std::int32_t> neighbor;  // 4 #T: tet across face i of tet t, -1 on the hull
                                        // (a std::vector on huge pages, core/uninit_vector.hpp)
  std::size_t hull_faces = 0;          // faces with neighbor -1
  std::size_t interior_faces = 0;      // triangles shared by two tets (each counted once)
  std::size_t num_tets() const { return neighbor.size() / 4; }
  std::int32_t operator()(std::size_t t, int i) const { return neighbor[4 * t + std::size_t(i)]; }
};

// Caps the mesh at 2^30 - 1 tets (face references 4 t + i in 32 bits) and 2^31 - 1 points;
// throws vseg::Error beyond, or on a non-conforming mesh (see above).
TetAdjacency tet_adjacency(const TetMesh& mesh);

}  // namespace vseg
