// Step 4 of the adaptation loop (mesh/adapt.hpp), depth refinement (issue 13's boundary
// fidelity; DEVIATION: not in thesis 5.2, whose steps 1 and 3 split mesh edges and add the
// closest edge points of vertices; in the spirit of the facet-distance criterion of surface
// Delaunay refinement).
//
// Steps 1-3 put vertices on the image edges wherever a mesh edge crosses them or a vertex
// lies near them. What they miss is a surface that passes through a tet without crossing
// any of its edges near the middle: along a crease or at a corner, a tet whose corners lie
// on the two faces (a chord across the crease) and one far off them holds the edge points of
// the crease deep inside; so does a long chord of a curved surface. The faces between such
// a tet and its neighbours are far from the surface (on bench_mesher's box at 5k faces,
// vertices 4-5 mm off it: the Hausdorff distance of the mesh's surface).
//
//   depth(p, t) = min over the four faces of t of the distance from p to the face's plane
//
// is, for an edge point p in tet t, how far the surface reaches inside t. Every edge point
// (CannyResult::position, then the crease points when there are any) is located in the
// triangulation (Triangulation::locate from a tet of its nearest vertex), and of the tets
// holding one deeper than depth_mm, each gives its deepest point (ties: the lower point
// index) as a candidate vertex. The loop filters them by L_min only (a point the surface
// needs, where the sizing field would have none) and the alpha_min guard, and inserts them.
// A face of the surface itself holds its edge points at a depth of their scatter about it
// (hundredths of a voxel on a plane; a chord of length L on a surface of radius R, L^2/8R):
// below the default 0.5 voxel, so flat and gently curved surfaces are left as they are.
// OpenMP over the points, the per-tet maximum sequential in point order: the same
// candidates for any thread count.
#pragma once
#include <cstddef>
#include <vector>

#include "core/mesh.hpp"
#include "delaunay/triangulation.hpp"
#include "spatial/kdtree.hpp"

namespace vseg {

// min over the four faces of tet (a, b, c, d) of the distance from p to the face's plane
// (mm; the depth of p in the tet when p is inside it); a face of collinear corners counts 0.
double depth_in_tet(const double* a, const double* b, const double* c, const double* d, const double* p);

struct DepthCandidates {
  Points points;            // one per tet holding an edge point deeper than depth_mm: its deepest
  std::size_t located = 0;  // edge points inside a finite tet
  double max_depth = 0;     // mm, the deepest edge point of any tet
};

// edge_points (with `nearest`, their nearest vertices in tri as update_edge_nearest keeps
// them, or nullptr) and extra points (the crease points; no nearest vertices: each walk
// starts at the previous point's tet). depth_mm > 0.
DepthCandidates deep_edge_points(const Triangulation& tri, const Points& edge_points,
                                 const std::vector<Neighbor>* nearest, const Points& extra, double depth_mm,
                                 int threads = 0);

// The slow twin: every finite tet tested for every point with exact orientation tests
// (closed tets; the first tet in slot order holding it), then the same per-tet maximum.
DepthCandidates deep_edge_points_reference(const Triangulation& tri, const Points& edge_points, const Points& extra,
                                           double depth_mm);

}  // namespace vseg
