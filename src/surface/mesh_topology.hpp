// Topological checks and adjacency of triangle meshes: edge table, closedness,
// manifoldness, connected components, Euler characteristic, CSR vertex adjacency.
#pragma once
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"

namespace vseg {

struct TopologyReport {
  std::size_t vertices_used = 0, edges = 0, faces = 0;
  std::size_t boundary_edges = 0;        // edges with one face
  std::size_t nonmanifold_edges = 0;     // edges with more than two faces
  std::size_t inconsistent_edges = 0;    // two faces traversing the edge the same way
  std::size_t nonmanifold_vertices = 0;  // faces around the vertex form more than one fan
  std::size_t degenerate_faces = 0;      // a face repeating a vertex index
  std::size_t components = 0;            // face-connected components
  long long euler = 0;                   // V - E + F over used vertices
  bool closed_manifold() const {
    return boundary_edges == 0 && nonmanifold_edges == 0 && inconsistent_edges == 0 &&
           nonmanifold_vertices == 0 && degenerate_faces == 0;
  }
};

TopologyReport analyze_topology(const TriMesh& mesh);

// CSR vertex adjacency: neighbours of v are adj[offset[v] .. offset[v+1]), sorted, unique.
struct VertexAdjacency {
  std::vector<std::uint32_t> offset;  // #V + 1
  std::vector<std::uint32_t> adj;
};
VertexAdjacency vertex_adjacency(const TriMesh& mesh);

// Every half-edge of the mesh as the key min(a, b) << 32 | max(a, b), sorted (an edge used by
// n faces appears n times). OpenMP sort.
std::vector<std::uint64_t> sorted_edge_keys(const TriMesh& mesh);
// Vertices on a boundary edge (a key that appears once), from sorted_edge_keys.
std::vector<char> boundary_vertices(const std::vector<std::uint64_t>& sorted_keys, std::size_t num_points);
std::vector<char> boundary_vertices(const TriMesh& mesh);

// Signed volume enclosed by a closed mesh (positive when faces are counter-clockwise seen
// from outside), by the divergence theorem.
double signed_volume(const TriMesh& mesh);
double surface_area(const TriMesh& mesh);

}  // namespace vseg
