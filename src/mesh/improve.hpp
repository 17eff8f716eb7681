// Sliver removal: improvement of the adapted mesh's worst tets by local operations, after
// the adaptation loop (issue 13; the thesis left the slivers near the boundaries open, §6.2).
//
// The quality of a tet is its minimal dihedral angle (degrees); the quality of a set of tets
// is that of its worst. Every operation replaces a small set of tets by another one covering
// the same region and is kept only when the worst tet of the set gets strictly better (and it
// adds no tet crossing an image edge surface, mesh/move_constraints.hpp), so the
// mesh's minimum never decreases, every tet stays positively oriented (checked with the exact
// orient3d) and the tets keep tessellating the same domain. The operations, in the spirit of
// aggressive tetrahedral mesh improvement (Klingner & Shewchuk 2007):
//
//   edge removal     the n tets around an interior edge ab (n = 3..max_ring) are replaced by
//                    2(n - 2) tets: a triangulation of the ring polygon joined to a and b; the
//                    best triangulation (max-min quality) is found by dynamic programming over
//                    the polygon's sub-chains (Shewchuk 2002). n = 3 is the 3-2 flip, n = 4
//                    the 4-4 flip. An edge on a box face (an open ring of n tets, n + 1
//                    ring vertices) is removed the same way, the face's diagonal swapped.
//   2-3 flip         the two tets sharing a face are replaced by the three around the edge
//                    joining their apexes.
//   contraction      a vertex b of a short edge ab (at most contract_ratio of the bad tet's
//                    longest edge; tried only when no flip helps the tet) merges into a
//                    (which stays where it is): the tets around the edge vanish, b's other
//                    tets take a instead; only when the mesh stays a manifold tessellation
//                    (the link condition, Lk(a) & Lk(b) = Lk(ab), Dey et al. 1999, in the
//                    mesh closed by a ghost vertex joined to every hull face, so that it holds
//                    for vertices on the box too) and a meets b's constraints (a on every box
//                    plane b is on; for a surface vertex b, a within b's surface slab), so no
//                    box feature and no surface is lost. (Box vertices too: on Cranium the
//                    tets with a corner on the box were 8% of the tets and 42% of those
//                    below 30 deg while their vertices could not be merged.)
//   insertion        the last resort for a tet no flip or contraction helps: a vertex at the
//                    midpoint of its longest interior edge splits the tets around the edge,
//                    then is smoothed; kept only if the region's worst tet got better. At most
//                    max_insert_fraction of the input's vertex count in all (worst tets
//                    first), so the mesh keeps the size the sizing field gave it.
//   smoothing        a vertex of a bad tet moves to raise the worst of its tets: the ascent
//                    direction of the max-min problem (the point of least norm in the convex
//                    hull of the active tets' quality gradients, Freitag & Ollivier-Gooch
//                    1997), a backtracking line search, within the vertex's constraints
//                    (mesh/move_constraints.hpp: box vertices stay on the box, surface
//                    vertices on their edge surface).
//
// Conformity, before the passes: the adaptation can leave a mesh edge that pierces an image
// edge surface between the surface's vertices (both endpoints off it, on its two sides, its
// ring of tets around it on the surface); the tets around it straddle the surface, and the
// faces the classifier extracts then run through off-surface vertices (on the solids of
// bench_mesher: Hausdorff distances of several mm). Each such edge (endpoints of opposite
// MoveConstraints::side whose tangent planes both separate them, every ring vertex a
// surface vertex) is removed - the ring retriangulated, so that its triangles become
// surface faces - or else split at its crossing with the nearer tangent plane by a new
// surface vertex (smoothed on that plane). Either is kept when the region's worst tet stays
// at least min(conform_floor_deg, its worst before, target_deg); up to four rounds.
// Passes of (topological operations on every tet below target_deg, worst first; smoothing of
// every vertex of such a tet) repeat until a pass no longer improves the worst tet or the
// number of tets below target_deg. The topological operations run one at a time; a pass's
// smoothing runs in colour classes (greedy, in the pass's order: no two vertices of a class
// share a tet), the vertices of a class at once on the OpenMP threads, so the result depends
// only on the input, not on the thread count (Cranium, 2 threads: the sliver removal 5.1 ->
// 3.5 s; head phantom 5.9 -> 4.1 s, min dihedral 25.8 -> 24.7 deg from the new order).
// The improved mesh is no longer Delaunay; every later stage (rasterisation, region surfaces,
// features) takes any conforming tet mesh.
#pragma once
#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <vector>

#include "core/mesh.hpp"
#include "io/json.hpp"
#include "mesh/move_constraints.hpp"
#include "volume/canny3d.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct ImproveParams {
  double target_deg = 32;  // tets whose min dihedral is below this are worked on (a margin over 30)
  int max_passes = 20;
  int max_ring = 9;         // largest edge ring removed
  int smooth_steps = 6;     // line searches per vertex and pass
  double contract_ratio = 0.5;  // contract only edges at most this fraction of the tet's longest
  double max_insert_fraction = 0.1;  // insert at most this fraction of the input's vertices
  std::size_t max_vertices = 0;      // and none once the mesh has this many vertices (0: no cap;
                                     // the mesher's --max-vertices mode: mesher.cpp)
  bool conform = true;               // the conformity step (header)
  double conform_floor_deg = 15;     // how low the conformity step may take a region's worst tet
  bool keep_sides = true;            // topological operations add no tet crossing a surface
  double release_below_deg = 32;     // remove_slivers: tets still below this get a second stage
                                     // without the crossing test (0: none; header)
  int release_stages = 6;            // remove_slivers: the second stage at most this many times,
  double release_gain = 0.1;         // again while a run cuts the tets below 30 deg by this fraction
  double sides_below_deg = 15;       // remove_slivers: tets still below this get a third stage
                                     // that may add tets crossing a surface (0: none; header)
};

struct ImprovePass {
  std::size_t edge_removals = 0, flips23 = 0, contractions = 0, insertions = 0, smoothed = 0;
  double min_dihedral_deg = 0;
  std::size_t below_30 = 0;  // tets with min dihedral < 30 deg after the pass
  std::size_t tets = 0;
  double seconds = 0;
  double topology_seconds = 0, smoothing_seconds = 0;  // of which the topological operations, the smoothing
};

// The conformity step before the passes (header): edges with endpoints on the two sides of a
// surface, before and after, and how they went.
struct CrossingEdges {
  std::size_t before = 0, removed = 0, split = 0, after = 0;
  std::size_t skipped = 0;  // (last round) left alone: a ring vertex off the surface
};

struct ImproveResult {
  double initial_min_dihedral_deg = 0;
  std::size_t initial_below_30 = 0, initial_tets = 0;
  CrossingEdges crossings;
  std::vector<ImprovePass> passes;
  std::size_t released_passes = 0;           // remove_slivers' second and third stages: their passes (the last ones)
  std::size_t undone_passes = 0;             // remove_slivers: passes of a repeated second stage undone
                                             // (more tets below 30 deg, worst tet no better; not in passes)
  std::vector<std::uint32_t> kept_vertices;  // for each point of the improved mesh, its input
                                             // point (0xffffffff: inserted by the removal)
  Json report() const;
};

// Min dihedral angle of tet (a, b, c, d), degrees, when it is positively oriented (floating
// point signed volume > 0); -1 otherwise.
double tet_min_dihedral_deg(const double* a, const double* b, const double* c, const double* d);

// The triangulation of a polygon 0, 1, ..., n-1 (3 <= n <= kMaxRing) that maximises its worst
// triangle, triangle_quality(i, k, j) for i < k < j (edge removal's dynamic programme,
// O(n^3) calls at most). quality = -inf and no triangles when every triangulation has a
// triangle of quality -inf, or n is out of range; otherwise n - 2 triangles (i, k, j).
inline constexpr int kMaxRing = 16;
struct RingTriangulation {
  double quality = -std::numeric_limits<double>::infinity();
  std::vector<std::array<int, 3>> triangles;
};
// (A template, so that the sliver removal's quality function inlines: it runs for every edge
// of every bad tet tried.)
template <class Quality>
RingTriangulation best_ring_triangulation(int n, Quality&& triangle_quality) {
  constexpr double kNoTet = std::numeric_limits<double>::infinity();
  RingTriangulation r;
  if (n < 3 || n > kMaxRing) return r;
  // best[i][j]: the best worst-triangle quality over the triangulations of the sub-polygon
  // i, i+1, ..., j (closed by the chord j-i); split[i][j]: the apex k of the triangle on
  // the chord in that triangulation.
  double best[kMaxRing][kMaxRing];
  int split[kMaxRing][kMaxRing];
  for (int i = 0; i + 1 < n; ++i) best[i][i + 1] = kNoTet;
  for (int len = 2; len < n; ++len)
    for (int i = 0; i + len < n; ++i) {
      const int j = i + len;
      best[i][j] = -kNoTet, split[i][j] = -1;
      for (int k = i + 1; k < j; ++k) {
        const double sub = std::min(best[i][k], best[k][j]);
        if (sub <= best[i][j]) continue;  // cannot win: the triangle only lowers it
        const double v = std::min(sub, triangle_quality(i, k, j));
        if (v > best[i][j]) best[i][j] = v, split[i][j] = k;
      }
    }
  if (split[0][n - 1] < 0) return r;
  r.quality = best[0][n - 1];
  int stack[2 * kMaxRing][2], top = 0;
  stack[top][0] = 0, stack[top][1] = n - 1, ++top;
  while (top > 0) {
    --top;
    const int i = stack[top][0], j = stack[top][1];
    if (j - i < 2) continue;
    const int k = split[i][j];
    r.triangles.push_back({i, k, j});
    stack[top][0] = i, stack[top][1] = k, ++top;
    stack[top][0] = k, stack[top][1] = j, ++top;
  }
  return r;
}


// Improves `mesh` in place (its tets; its points move within `constraints`, which must have
// one entry per point, and contractions remove some: kept_vertices maps the new points to
// the old). Cell fields are dropped (the tets change), except `region` when it has a value
// per tet: then no operation spans tets of different regions (flips, edge removals,
// contractions and insertions work inside one region, whose label the new tets take), so the
// interfaces between regions change only as their vertices move (within `constraints`), and
// the improved mesh keeps a region per tet (`vseg run` removes the slivers of its classified
// mesh this way: vseg/stages.hpp, remove_slivers_keeping_segmentation).
ImproveResult improve_mesh(TetMesh& mesh, const MoveConstraints& constraints, const ImproveParams& params = {});

// The mesher's sliver removal: improve_mesh with the constraints of the image box (`grid`)
// and of the image edges the mesh was adapted to (their sub-voxel positions and normals).
// The crossing test of the side vertices (mesh/move_constraints.hpp) keeps tets from being
// smoothed across a nearby surface, and with it some bad tets cannot be repaired: when the
// worst tet is still below release_below_deg, a second stage runs improve_mesh on the tets
// below that angle, with the constraints of the improved mesh minus the crossing test.
// Measured on the head phantom / Cranium (2026-12-24, bench_mesher --no-solids; the head's
// oracle F, each tet its majority truth tissue, by bench_segment --stage-oracle):
//   no crossing test             min dihedral 25.6 / 13.0 deg, 99.73% / 96.30% >= 30 deg, F bone 0.9253
//   crossing test alone                       23.0 /  6.7 deg, 99.43% / 95.14%,          F bone 0.9324
//   crossing test, release at 20              23.0 /  6.7 deg, 99.43% / 95.12%,          F bone 0.9324
//   crossing test, release at 32 (default)    26.8 / 10.0 deg, 99.93% / 97.99%,          F bone 0.9315
// (soft F 0.9682 -> 0.9693). The second stage runs again, on constraints taken afresh from
// the mesh it left (each vertex's nearest edge point and tangent plane where it now is, its
// move radius and the insertion budget anew), while a run cuts the tets below 30 deg by at
// least release_gain, at most release_stages times: on Cranium 1941 -> 930 -> 679 -> 546 ->
// 464 tets below 30 deg (97.98 -> 99.62% >= 30 deg, min 10.5 -> 15.1 deg, 19.4k -> 22.3k
// vertices; with box contractions). A run that leaves more tets below 30 deg and no better
// worst tet is undone and ends the repetition (its operations follow the local max-min rule,
// which may trade one bad tet for several less bad ones: on Cranium with the edge points'
// column rule, volume/edge_level.hpp, the last run took 552 -> 639 tets below 30 deg at the
// same minimum, 99.548% -> 99.477% >= 30 deg; undone_passes counts them). A third stage
// works on the tets still below sides_below_deg with keep_sides off (flips and insertions
// may then add tets crossing a surface): Cranium 10.0 -> 13.0 deg (97.99% >= 30 deg either
// way); the head phantom never gets there. Its worst tets are then the box's (three corners
// on a box face, big tets of the air around the head), which insertion cannot split (it
// splits interior edges only). On the clean solids of bench_mesher (box, pyramid, sphere)
// the test rarely applies: mean distances within 1%, Hausdorff -10% to +15% by row.
// surface (ids into edges.position, or null): the surfaces as triangles between the edge
// points, whose vertices then slide on them (within a band: SurfacePatches,
// mesh/move_constraints.hpp) instead of on tangent planes, in the first two stages; the third
// slides on tangent planes again. `vseg run` passes the interfaces of its classified mesh
// (label_interface_points). Measured on the CT head phantom (bench_segment, max-flow; the
// classified mesh's bone F before the removal 0.9712, on 0.5 x 0.5 x 2 mm voxels 0.9502):
//                               bone F   aniso bone F   min dihedral (aniso)   >= 30 deg (aniso)
//   tangent planes              0.9681   0.9496         22.2 (10.9) deg        99.52% (95.36%)
//   patches, band 0             0.9712   0.9526         15.8 (8.9)             99.02% (94.94%)
//   patches, band 0.1 voxel     0.9706   0.9521         16.7 (16.0)            99.51% (95.80%)
//   patches, band 0.25 voxel    0.9662   0.9509         23.0 (15.9)            99.88% (96.81%)
// (on Cranium, vseg run: 10.3 / 4.8 / 4.9 / 8.4 deg min, 92.7 / 88.5 / 93.0 / 94.6% >= 30 deg;
// its worst tets lie near the box faces z = 0 and y = 244 mm). The default band is 0.1 voxel.
ImproveResult remove_slivers(TetMesh& mesh, const Grid& grid, const CannyResult& edges,
                             const ImproveParams& params = {},
                             const SurfaceTriangles* surface = nullptr);

}  // namespace vseg
