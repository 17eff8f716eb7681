// The iterative adaptation of a Delaunay mesh to the image (thesis §5.2), first version:
//
//   candidates: SUSAN corners and edge points thinned by the sizing field (the crease
//               points of edges.creases, when there are any, ahead of the edge points:
//               volume/creases.hpp), the 8 box corners (mesh/candidates.hpp): their
//               Delaunay triangulation covers the box
//   repeat until converged (new vertices < tolerance x #V) or the iteration count:
//     1. isotropic edge splitting: the crossings of every mesh edge with the image edges
//        (not within alpha of parallel), sub-edges split by eq. 4.1-4.3, new points
//        filtered against each other and the vertices (control metric, L_min) and by the
//        alpha_min guard (below), inserted (mesh/edge_split.hpp);
//     2. variational step: interior vertices to eq. 4.4's weighted circumcentre average,
//        boundary vertices attracted by the edge points nearest to them (corners weighted
//        more), hull (box) vertices and vertices exactly at a crease point fixed; Delaunay
//        restored by Triangulation::relocate (mesh/variational.hpp);
//     3. boundary refinement: the closest edge point of every vertex that is not on an
//        edge, filtered like the split points, inserted;
//     4. depth refinement (MeshParams::depth_tolerance > 0): the deepest edge point of every
//        tet that holds one deeper than the tolerance inside it, filtered by L_min and the
//        alpha_min guard, inserted (mesh/depth_refine.hpp).
//
// Every step keeps the triangulation Delaunay and its hull the box, so the tets tessellate
// the box after every iteration. Sliver removal is a later stage.
//
// The alpha_min guard (§5.2: "before a new vertex is inserted to the mesh, several
// constraints are checked - minimal length of edges that will arise (L_min), minimal
// dihedral angle inside newly created tetrahedra (alpha_min)"). With alpha_min > 0, every
// point that passed the L_min / control-metric filter of steps 1 and 3 is previewed
// (Triangulation::preview_insertion, in parallel: its Delaunay cavity in the current
// triangulation, read only) and dropped when one of the finite tets (boundary face, point)
// its insertion creates has a min dihedral angle below alpha_min. The guard is evaluated
// against the triangulation before the batch: the points of one batch do not see each
// other (a point kept here may, once its neighbours of the same batch are in, end in tets
// other than those previewed). A dropped point leaves its place to the next iteration's
// candidates. alpha_min = 0: no guard, no preview.
//
// Growth to a vertex count (§5.2: "grow the mesh (in the sense of number of vertices)
// until a predefined limit is reached"), MeshParams::max_vertices = N > 0. The sizing field
// is scaled, h_s = max(s h, L_min) (eq. 5.1 with T_avg scaled by s; L_min stays the bound
// of eq. 5.1 and of the filter), and the whole adaptation - initial candidates and
// triangulation from h_s, then the loop - is run for trial scales s until the final vertex
// count is within N +- 10%. The scales are chosen on the initial candidates alone
// (mesh/candidates.hpp, one KdTree for all: no triangulation, no loop, a fraction of a
// trial's time), "probes": the loop multiplies its initial count by some r, assumed in
// 1.1-1.5 with the defaults (measured: 1.28-1.56 on bench_mesher_labels' image, about 1.15
// on the 40^3 CT head phantom; adapt.cpp). The first trial is s = 1 when the unscaled candidates times an r in that
// range give N, else the scale whose candidates times the nearer end of the range do. The
// probe search steers by the model #V(s) ~ c I(s)^b, I(s) = integral over the box of h_s^-3
// (the vertex density of a mesh of edge length h_s goes as h_s^-3), applied to candidate
// counts: c from the last probe, b = 1 and then the secant slope of log count against log I
// through the last two, s solved from c I(s)^b = aim; it stops within 3% of the aim, after
// 4 probes, or when two probes' counts do not fall as s grows (the box lattice's levels
// make them jump; the nearest probe is taken). The next scales come from the same model on
// the trials' final counts: c from the last trial, b = 1 after one trial and then the
// secant slope through the last two uncapped ones, s solved from c I(s)^b = N, kept inside
// the bracket of the scales tried (else the geometric mean of the bracket). Each trial stops at 2N vertices (a cost bound; such a trial only tells "too
// many"). Stops:
//   "max_vertices"   N +- 10% reached (the result is that trial's mesh);
//   "l_min_bound"    even s_sat (h_s = L_min everywhere: the finest field L_min allows)
//                    gives fewer than 0.9 N; the result is the s_sat mesh, with its count;
//   "coarsest_field" more than 1.1 N even at s_max (s h beyond the box diagonal everywhere:
//                    no edge is split, the initial candidates are the SUSAN corners, one
//                    edge point and the 8 box corners); the result is that coarsest mesh;
//   "growth_trials"  no trial within N +- 10% after 8 trials; the closest one.
// A target below the count of the unscaled field (even below its initial mesh) is met by
// coarsening, s > 1: the initial candidates thin out with the field, so the mesh can have
// fewer vertices than the initial triangulation of h.
// Growth is as deterministic as one run: the scales depend only on vertex counts. The
// trials are in AdaptResult::growth; AdaptResult::iterations are those of the kept trial.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "delaunay/triangulation.hpp"
#include "io/json.hpp"
#include "mesh/params.hpp"
#include "spatial/kdtree.hpp"
#include "volume/canny3d.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct AdaptIteration {
  std::size_t split_candidates = 0, split_inserted = 0;  // step 1
  std::size_t split_rejected_alpha_min = 0;              //   filtered points dropped by the alpha_min guard
  std::size_t moved = 0;                                 // step 2
  std::size_t refine_candidates = 0, refine_inserted = 0;  // step 3
  std::size_t refine_rejected_alpha_min = 0;
  std::size_t depth_candidates = 0, depth_inserted = 0;  // step 4 (mesh/depth_refine.hpp)
  std::size_t depth_rejected_alpha_min = 0;
  double max_depth_mm = 0;  // the deepest edge point inside a tet, before step 4's insertions
  std::size_t vertices = 0, tets = 0;                    // after the iteration
  double boundary_distance_mm = 0;  // mean distance of the boundary vertices to their nearest edge point
  double min_dihedral_deg = 0;
  double seconds = 0;
  // of which: splitting (crossings and eq. 4.1-4.3), inserting the split points, the
  // variational step (targets and relocation), the boundary refinement (its points and their
  // insertion), the depth refinement, and the measures after the iteration (boundary
  // distance, min dihedral)
  double split_seconds = 0, split_insert_seconds = 0, variational_seconds = 0, refine_seconds = 0,
         depth_seconds = 0, measure_seconds = 0;
  Json to_json() const;
};

// One trial of the growth: the adaptation with the sizing field scaled by `scale`.
struct GrowthTrial {
  double scale = 1;
  std::size_t initial_vertices = 0, vertices = 0;
  std::size_t iterations = 0;
  std::string stop;  // of its loop: "converged", "iterations", "trial_cap" (stopped at 2N)
  double seconds = 0;
  Json to_json() const;
};

// One probe of the first trial's scale: the initial candidates alone at that scale.
struct GrowthProbe {
  double scale = 1;
  std::size_t candidates = 0;
  Json to_json() const;
};

struct Growth {
  std::uint64_t target = 0;  // MeshParams::max_vertices; 0: no growth
  double scale = 1;          // of the kept trial
  std::vector<GrowthProbe> probes;  // how the first trial's scale was chosen (header)
  std::vector<GrowthTrial> trials;
  Json to_json() const;
};

struct AdaptResult {
  Triangulation tri;
  std::size_t initial_vertices = 0;
  std::vector<AdaptIteration> iterations;
  // "converged", "iterations"; with growth: "max_vertices", "l_min_bound", "coarsest_field",
  // "growth_trials" (header)
  std::string stop;
  Growth growth;
  Json report() const;  // with "growth" when growth.target > 0
};

// The initial triangulation (§5.2, Fig. 5.2a): the candidate points of mesh/candidates.hpp
// and their Delaunay triangulation (reproducible: the same arrays for any thread count),
// timed as the stages "candidate points" and "initial delaunay".
struct InitialMesh {
  Triangulation tri;
  std::size_t from_corners = 0, from_edges = 0, from_box = 0;  // the candidates kept, by origin
                                                               // (from_edges: crease points too)
};
InitialMesh initial_mesh(const Volume<float>& h, const CannyResult& edges, const Points& corners, double L_min,
                         int threads = 0);

// The mesher's memory guard (issue 16's ceiling, core/memory.hpp, applied to the mesh a
// sizing field asks for, before it is built). sizing_vertex_estimate: the integral over the
// box of max(h, L_min)^-3, a vertex count to within a small factor (measured 2026-12-25: the
// loop's meshes hold 0.7-3.4 times it; the head phantom at L_min 0.8 mm, T_avg 8 mm: 1.75M
// estimated, 1.69M vertices after the loop, 3.2 GB peak for vseg mesh, ~1.8 KB a vertex).
// check_mesh_budget throws Error("<what>: ...; <hint>", with the count, the bytes and the ceiling)
// when `vertices` at kMesherBytesPerVertex exceed the memory ceiling: a field from a tiny
// L_min or T_avg is refused at once instead of filling the machine. initial_mesh checks its
// field, the growth to max_vertices its target.
inline constexpr double kMesherBytesPerVertex = 1500;
double sizing_vertex_estimate(const Volume<float>& h, double L_min);
void check_mesh_budget(double vertices, const std::string& what, const std::string& hint);

// Adapts `initial` (its vertices and tets; the candidates of initial_mesh for the same h,
// edges and corners). h: the sizing field (mm, eq. 5.1, on the image grid); edges: the
// image edges; corners: the SUSAN corners (world mm). threads <= 0: every OpenMP thread; the
// result is the same for any count. With params.max_vertices > 0 (growth, header) `initial`
// is the trial at s = 1's initial mesh; the other trials build theirs from h_s.
AdaptResult adapt_mesh(Triangulation initial, const Volume<float>& h, const CannyResult& edges, const Points& corners,
                       const MeshParams& params, int threads = 0);
// initial_mesh, then the adaptation (with growth: for every trial scale).
AdaptResult adapt_mesh(const Volume<float>& h, const CannyResult& edges, const Points& corners,
                       const MeshParams& params, int threads = 0);

// The scaled sizing field of the growth, h_s = max(s h, L_min) voxel by voxel (NaN stays).
Volume<float> scaled_sizing(const Volume<float>& h, double s, double L_min);

// The alpha_min guard of one batch (header): for each of candidates[keep[k]], 1 if inserting
// it alone into tri would create a finite tet with min dihedral below alpha_min_deg
// degrees, or it equals a vertex; else 0. vertices: a KdTree over the inserted vertices of
// tri, its ids indexing vertex_ids (the walk starts at a tet of the nearest vertex).
// OpenMP; the same answer for any thread count.
std::vector<std::uint8_t> alpha_min_rejects(const Triangulation& tri, const KdTree& vertices,
                                            const std::vector<VertexId>& vertex_ids, const Points& candidates,
                                            const std::vector<std::uint32_t>& keep, double alpha_min_deg,
                                            int threads = 0);

}  // namespace vseg
