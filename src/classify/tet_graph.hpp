// The tet face-adjacency graph of a mesh [thesis Fig. 5.5a] in the max-flow layout, built
// straight from the mesh's face adjacency into the arrays the max-flow solver runs on
// (cluster::PairedGraph, MaxFlow::assign_graph): no edge list, no sort.
//
// Nodes are tets; edge e is an interior face, numbered in order of (t, i) over the faces
// i = 0..3 of tet t whose neighbour t' is greater than t, so edge_u(e) = t < edge_v(e) = t'.
// The arcs of tet t are listed in out[] in the order of its faces (face i before face i + 1,
// hull faces skipped). Construction, two passes over the 4 #T faces:
//   1. per tet the number of faces to a larger neighbour (its edges) and to any neighbour
//      (its arcs); prefix sums give each tet its first edge id and first out position;
//   2. per tet and face: to a larger neighbour, the next edge id of t (arc 2e, head t',
//      and head t for the reverse arc 2e + 1); to a smaller neighbour t', the edge of t' that
//      is this face: the rank of t among the larger neighbours of t' (a scan of t''s 4
//      faces), arc 2e + 1.
// Both passes are OpenMP loops writing disjoint entries, so the arrays do not depend on the
// thread count. face[e] = 4 t + i names the face of the lower tet, area[e] its area (mm^2);
// graph.w is left at the areas (callers set their weights).
#pragma once
#include <cstdint>
#include <vector>

#include "cluster/graph_builders.hpp"
#include "core/mesh.hpp"
#include "mesh/tet_adjacency.hpp"

namespace vseg {

struct TetGraph {
  cluster::PairedGraph graph;       // n = #T; w = area
  UninitVector<std::uint32_t> face;  // #E: 4 t + i of the lower tet t
  UninitVector<double> area;         // #E: mm^2
};

// Throws Error when the adjacency does not belong to the mesh (size) or is not symmetric.
// with_areas = false leaves area and graph.w empty (a caller with weights of its own),
// with_faces = false leaves face empty.
TetGraph tet_face_graph(const TetMesh& mesh, const TetAdjacency& adjacency, bool with_areas = true,
                        bool with_faces = true);

}  // namespace vseg
