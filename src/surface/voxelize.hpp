// Partial-volume voxelisation of a closed triangle mesh onto a Grid.
//
// Sampling (same voxel-centre convention as volume/volume.hpp and the solid rasteriser in
// volume/phantom_solids.hpp): voxel (i,j,k) covers [i-1/2, i+1/2] x [j-1/2, j+1/2] x
// [k-1/2, k+1/2] in index space. Each voxel row along x is crossed by n x n sample lines at
// (y, z) = (j + (sj + 1/2)/n - 1/2, k + (sk + 1/2)/n - 1/2); along each line the inside
// intervals are found EXACTLY from the sorted crossings with the surface, and a voxel's value
// is the mean over its n^2 lines of the length of the line inside the solid within the voxel.
// This equals n x n x n point supersampling in the limit of infinitely many samples along x,
// i.e. it is exact along x and sampled in y and z.
//
// Inside test (robust ray crossing). The mesh is mapped to continuous index coordinates and
// projected along x onto the (y, z) plane. A line hits a projected triangle iff its point lies
// inside by the three 2-D edge functions, each evaluated with its endpoints in a canonical
// (lexicographic) order and negated if needed, so the two triangles sharing an edge see exactly
// opposite values; a zero value (the line passes through an edge or vertex) is resolved by the
// "top-left" rule on the edge's direction, so exactly one triangle of a consistently oriented
// fan claims a shared edge or vertex and silhouette edges are claimed by both or neither.
// Each hit is a signed crossing (sign of the triangle normal's x component); the winding
// number along the line is accumulated in x order and the line is inside where it is != 0
// (for a closed surface this is the parity rule, but insensitive to the mesh's orientation).
//
// Cost: O(#F + #crossings log) with triangles binned to z slabs; OpenMP over slabs.
// (Timings and a volume check against the divergence theorem on the Stanford bunny:
// paper/measurements_from_code_comments.md.)
#pragma once
#include "core/mesh.hpp"
#include "volume/volume.hpp"

namespace vseg {

// Fraction in [0,1] of each voxel of `grid` inside the closed mesh (world mm coordinates).
// Shape: grid.dims, x fastest. Throws Error when the mesh is empty, has out-of-range indices,
// non-finite points, or is not closed (an edge, after welding identical points, used by an
// odd number of triangles). `what` names the mesh in messages.
Volume<float> voxelize_mesh_fraction(const TriMesh& mesh, const Grid& grid, int supersample = 4,
                                     const std::string& what = "mesh");

// Number of edges (after welding identical points) used by an odd number of triangles;
// 0 for a closed surface.
std::size_t count_open_edges(const TriMesh& mesh);

}  // namespace vseg
