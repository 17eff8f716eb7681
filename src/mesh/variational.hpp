// Variational meshing and the boundary refinement's candidate points, the second and third
// steps of the iterative adaptation [thesis 4.1 eq. 4.4; 5.2 "Variational Meshing",
// "Boundary Refinement"]. These compute target positions and candidate points; moving the
// vertices (Triangulation::relocate) and inserting points is the adaptation loop's job.
//
// 1. odt_targets: interior vertices, eq. 4.4 (Alliez et al.'s VTM with the mass density
//    1/h^3 of a one-point approximation of the sizing field per tet):
//      X*_i = ( sum_{T_j in Omega_i} |T_j| / h^3(G_j) c_j ) / ( sum_{T_k in Omega_i} |T_k| / h^3(G_k) )
//    Omega_i the 1-ring of X_i (its incident finite tets), |T| a tet's volume, G its
//    centroid, c its circumcentre, h sampled at G (SizingSampler). Per tet
//      d_a = p_a - p_0 (a = 1..3),  D = d_1 . (d_2 x d_3) = 6 |T|  (> 0: positive orientation)
//      c = p_0 + N / (2 D),  N = |d_1|^2 (d_2 x d_3) + |d_2|^2 (d_3 x d_1) + |d_3|^2 (d_1 x d_2)
//    and the weighted circumcentre is formed as |T| c = |T| p_0 + N / 12, which stays
//    bounded for a nearly flat tet whose circumcentre runs off (its weight vanishes with it).
//    Input: the Triangulation itself, not a TetMesh plus incidence: its flat tet arrays give
//    each tet once (one circumcentre per tet, scattered to its 4 corners, where a per-vertex
//    incident_tets() walk would compute every tet 4 times and search its ring linearly),
//    vertex ids are the ones relocate() takes, and the ghost tets tell the hull vertices.
//    Hull vertices (corners of a ghost tet) keep their position: their ring is open, eq. 4.4
//    would pull them inwards and shrink the domain (the volume's box corners are hull
//    vertices). Per-tet terms in parallel, the scatter sequential in slot order: the result
//    does not depend on the thread count.
//
// 2. attraction_sums: boundary vertices (5.2 "Variational Meshing"). Every edge voxel V_i
//    finds its nearest mesh vertex S_j (KdTree, tie: smallest id) and adds, at S_j,
//      W_j += w_i d(V_i, S_j),    X_j += w_i d(V_i, S_j) V_i
//    with w_i = 1 for edge points and w_i = corner_weight for corner points (the SUSAN
//    corners, "weighted according to the point type ... corners significantly greater");
//    a vertex with W_j > 0 moves to X_j / W_j. V_i is the edge voxel's sub-voxel position
//    (CannyResult::position), not its centre: the average then lies on the detected
//    surface (a plane of edge points gives a target on the plane) instead of on the voxel
//    lattice. The weight grows with the distance, as the thesis writes it: a vertex
//    already at a corner C gets no pull from it (d = 0) while the edge points around still
//    pull. Repeated steps settle where X - C = E / (W_edges + corner_weight |X - C|) with
//    E = sum_edges d_i (V_i - C), i.e. about sqrt(|E| / corner_weight) from C: with the
//    default 1000 and 100 edge points about 2 mm away on the faces of an octant
//    (|E| ~ 400 mm^2) that is ~0.6 mm; a larger weight brings it closer.
//    Boundary vertex = a vertex that is the nearest vertex of at least one edge or corner
//    point (count > 0). The thesis's test is "a non-zero distance sum"; the two differ only
//    for a vertex whose points all coincide with it, which is on the edge already and must
//    stay there, not be moved as an interior vertex.
//    Nearest queries in parallel (KdTree::nearest_batch), accumulation sequential in
//    point order (edge points, then corners): deterministic.
//
// 3. variational_targets: the step's target of every vertex: boundary vertices by 2,
//    interior ones by 1, hull vertices and vertices not inserted fixed.
//
// 4. boundary_refinement_points (5.2 "Boundary Refinement"): accumulators per vertex with
//    the closest edge point among the edge voxels that have the vertex as their nearest
//    vertex (distance initialised to d_max; replaced only by a strictly smaller distance,
//    so ties keep the earlier edge point). Every vertex whose accumulator holds a distance
//    below d_max and which is not itself on an image edge contributes its edge point as a
//    candidate new vertex. "On an image edge": the voxel containing the vertex (index
//    rounded to nearest) is an edge voxel of the mask; outside the grid it is not.
#pragma once
#include <cstdint>
#include <limits>
#include <vector>

#include "core/mesh.hpp"
#include "delaunay/triangulation.hpp"
#include "mesh/sizing_sampler.hpp"
#include "spatial/kdtree.hpp"
#include "volume/volume.hpp"

namespace vseg {

// The inserted vertices of tri in id order (points), and their ids.
Points inserted_points(const Triangulation& tri, std::vector<VertexId>& ids);

// 1 for every vertex that is a corner of a ghost tet (on the convex hull), else 0; #V.
std::vector<std::uint8_t> hull_vertices(const Triangulation& tri);

// Eq. 4.4: 3 #V target coordinates; hull vertices and vertices not inserted keep their
// position. OpenMP (threads <= 0: the default); deterministic.
std::vector<double> odt_targets(const Triangulation& tri, const SizingSampler& h, int threads = 0);

// The surface attraction (variational_targets with `surface` set; MeshParams::attraction_slab
// > 0, the default): the thesis's sum of step 2 averages every edge point whose nearest
// vertex is S_j, weighted by its distance, and where two surfaces are near (the two tables of
// a skull, a cortical shell and the diploe inside it) the cell of a vertex holds points of
// both: the distance weight favours the far surface and the average lands between the two,
// inside the tissue. On the CT head phantom the vertices on the bone surface ended a median
// 0.56 mm from the nearest edge point (0.21 mm before the loop). Here a boundary vertex X_j
// (no corner among its points) first finds its own nearest edge point E, with unit normal
// n; of its cell's edge points V_i only those of E's surface count: |(V_i - E) . n| <= slab
// and n_i . n >= min_cos (signed: the two faces of a thin plate have opposite gradients);
// their plain average C, projected onto E's tangent plane, is the target:
//   X*_j = C - ((C - E) . n) n,     or X_j - ((X_j - E) . n) n when none counts.
// The average spreads the vertices along the surface as the thesis's does (each moves to
// the middle of the surface patch it is nearest to); the projection puts them on it.
// Vertices with corners among their points keep the thesis's weighted average.
struct SurfaceAttraction {
  const Points* normals = nullptr;    // #E unit normals of the edge points (CannyResult::normal)
  const KdTree* edge_tree = nullptr;  // over the edge points, ids = edge point indices
  double slab_mm = 0;                 // > 0 turns the surface attraction on
  double min_cos = 0.7;               // n_i . n of the points that count (~45 degrees)
  bool on() const { return slab_mm > 0 && normals && edge_tree; }
};

struct AttractionParams {
  double corner_weight = 1000;  // w of a corner point (edge points: 1), >= 0
  SurfaceAttraction surface;    // off by default here; the adaptation loop turns it on
};

// The surface attraction's targets (above) of the vertices `pts` that are the nearest vertex
// of at least one edge point; nearest: every edge point's nearest vertex (ids = indices into
// pts). Returns #pts targets (a vertex with no edge point keeps its position) and, in
// edge_count, how many edge points each vertex is nearest to. OpenMP for the queries, the
// sums sequential in edge point order: deterministic.
std::vector<Vec3> surface_attraction_targets(const Points& pts, const Points& edge_points,
                                             const std::vector<Neighbor>& nearest, const SurfaceAttraction& sa,
                                             int threads, std::vector<std::uint32_t>& edge_count);

// Accumulators of the attraction, indexed like the tree's points.
struct Attraction {
  std::vector<double> sum_w;          // W_j = sum w_i d_i
  std::vector<double> sum_wx;         // X_j = sum w_i d_i V_i, 3 per vertex
  std::vector<std::uint32_t> count;   // points (edge and corner) whose nearest vertex is j
  // X_j / W_j, or `fallback` (the vertex's position, say) when W_j = 0.
  Vec3 target(std::size_t j, Vec3 fallback) const;
};

// The attraction over the vertex set of `vertices` (tree ids = vertex indices).
// edge_nearest (optional): the nearest vertex of every edge point (ids = vertex indices,
// d2), as vertices.nearest_batch gives it; the query is then not repeated.
Attraction attraction_sums(const KdTree& vertices, const Points& edge_points, const Points& corners,
                           const AttractionParams& params = {}, int threads = 0,
                           const std::vector<Neighbor>* edge_nearest = nullptr);

enum class VertexRole : std::uint8_t {
  absent,    // not inserted (a duplicate): fixed
  hull,      // on the convex hull: fixed
  interior,  // moved by eq. 4.4
  boundary,  // moved by the attraction (or fixed when its sum is 0)
};

struct VariationalTargets {
  std::vector<double> xyz;        // 3 #V target coordinates
  std::vector<VertexRole> role;   // #V
};

// The variational step's targets for every vertex of tri. edge_points: the edge voxels'
// sub-voxel positions (CannyResult::position); corners: SusanResult::corners (may be
// empty).
// edge_nearest (optional): the nearest inserted vertex of every edge point (ids = VertexIds,
// d2 = sq_dist, the KdTree's tie rule: smallest id at equal d2), known to the caller; the
// result is the same as without it.
VariationalTargets variational_targets(const Triangulation& tri, const SizingSampler& h, const Points& edge_points,
                                       const Points& corners, const AttractionParams& params = {},
                                       int threads = 0, const std::vector<Neighbor>* edge_nearest = nullptr);

// The vertices whose target differs from their position and those targets, in id order,
// ready for Triangulation::relocate(ids, new_xyz).
void moved_vertices(const Triangulation& tri, const VariationalTargets& targets, std::vector<VertexId>& ids,
                    std::vector<double>& new_xyz);

struct RefinementCandidates {
  Points points;                      // the closest edge point of each contributing vertex
  std::vector<std::uint32_t> vertex;  // the vertex (tree id / vertex id), increasing
  std::vector<double> distance;       // mm, from the vertex to its point
};

// Boundary refinement over the vertex set of `vertices` (tree ids). edge_mask: the edge
// voxels (CannyResult::edges), for the "vertex on an image edge" test.
RefinementCandidates boundary_refinement_points(const KdTree& vertices, const Points& edge_points,
                                                const Volume<std::uint8_t>& edge_mask,
                                                double d_max = std::numeric_limits<double>::infinity(),
                                                int threads = 0);
// Same over the inserted vertices of tri; `vertex` holds vertex ids. nearest_out (optional):
// the nearest inserted vertex of every edge point (ids = VertexIds, d2), the query made here.
RefinementCandidates boundary_refinement_points(const Triangulation& tri, const Points& edge_points,
                                                const Volume<std::uint8_t>& edge_mask,
                                                double d_max = std::numeric_limits<double>::infinity(),
                                                int threads = 0, std::vector<Neighbor>* nearest_out = nullptr);
// The first overload with the query given (ids = tree ids); boundary_refinement_points(
// vertices, ...) is this with vertices.nearest_batch of the edge points.
RefinementCandidates boundary_refinement_points(const KdTree& vertices, const Points& edge_points,
                                                const std::vector<Neighbor>& nearest,
                                                const Volume<std::uint8_t>& edge_mask, double d_max);

// The nearest inserted vertex of every edge point (ids = VertexIds, d2; the KdTree's tie
// rule, smallest id at equal d2), kept up to date across insertions: the adaptation loop
// (adapt.cpp) asks for it three times an iteration (attraction, refinement, boundary
// distance), and between two of them vertices are only added. Vertices inserted after `next`
// are then queried alone (a KdTree over them) and merged, (d2, id) lexicographic: their ids
// are larger than every older one, so an older vertex keeps a tie, as in a query over all.
// The caller sets valid = false when vertices move (relocate).
struct EdgeNearest {
  std::vector<Neighbor> near;
  VertexId next = 0;   // vertices with smaller ids are accounted for
  bool valid = false;  // false after vertices moved
};
// en for the current inserted vertices of tri (above). OpenMP; the same answer for any
// thread count, and the same as a query over all inserted vertices.
void update_edge_nearest(const Triangulation& tri, const Points& edge_points, EdgeNearest& en, int threads = 0);

}  // namespace vseg
