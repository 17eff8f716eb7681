// The iterative adaptation of a Delaunay mesh to the image (thesis §5.2), first version:
//
//   candidates: SUSAN corners and edge points thinned by the sizing field, the 8 box
//               corners (mesh/candidates.hpp): their Delaunay triangulation covers the box
//   repeat until converged (new vertices < tolerance x #V), the vertex limit, or the
//   iteration count:
//     1. isotropic edge splitting: the crossings of every mesh edge with the image edges
//        (not within alpha of parallel), sub-edges split by eq. 4.1-4.3, new points
//        filtered against each other and the vertices (control metric, L_min), inserted
//        (mesh/edge_split.hpp);
//     2. variational step: interior vertices to eq. 4.4's weighted circumcentre average,
//        boundary vertices attracted by the edge points nearest to them (corners weighted
//        more), hull (box) vertices fixed; Delaunay restored by Triangulation::relocate
//        (mesh/variational.hpp);
//     3. boundary refinement: the closest edge point of every vertex that is not on an
//        edge, filtered like the split points, inserted.
//
// Every step keeps the triangulation Delaunay and its hull the box, so the tets tessellate
// the box after every iteration. Planned (issue 13): the alpha_min guard on the tets a new
// vertex creates, sliver removal, growing to --max-vertices by scaling the sizing field.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "delaunay/triangulation.hpp"
#include "io/json.hpp"
#include "mesh/params.hpp"
#include "volume/canny3d.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct AdaptIteration {
  std::size_t split_candidates = 0, split_inserted = 0;  // step 1
  std::size_t moved = 0;                                 // step 2
  std::size_t refine_candidates = 0, refine_inserted = 0;  // step 3
  std::size_t vertices = 0, tets = 0;                    // after the iteration
  double boundary_distance_mm = 0;  // mean distance of the boundary vertices to their nearest edge point
  double min_dihedral_deg = 0;
  double seconds = 0;
  Json to_json() const;
};

struct AdaptResult {
  Triangulation tri;
  std::size_t initial_vertices = 0;
  std::vector<AdaptIteration> iterations;
  std::string stop;  // "converged", "max_vertices", "iterations"
  Json report() const;
};

// The initial triangulation (§5.2, Fig. 5.2a): the candidate points of mesh/candidates.hpp
// and their Delaunay triangulation (reproducible: the same arrays for any thread count),
// timed as the stages "candidate points" and "initial delaunay".
struct InitialMesh {
  Triangulation tri;
  std::size_t from_corners = 0, from_edges = 0, from_box = 0;  // the candidates kept, by origin
};
InitialMesh initial_mesh(const Volume<float>& h, const CannyResult& edges, const Points& corners, double L_min,
                         int threads = 0);

// Adapts `initial` (its vertices and tets; the candidates of initial_mesh for the same h,
// edges and corners). h: the sizing field (mm, eq. 5.1, on the image grid); edges: the
// image edges; corners: the SUSAN corners (world mm). threads <= 0: every OpenMP thread; the
// result is the same for any count.
AdaptResult adapt_mesh(Triangulation initial, const Volume<float>& h, const CannyResult& edges, const Points& corners,
                       const MeshParams& params, int threads = 0);
// initial_mesh, then the adaptation.
AdaptResult adapt_mesh(const Volume<float>& h, const CannyResult& edges, const Points& corners,
                       const MeshParams& params, int threads = 0);

}  // namespace vseg
