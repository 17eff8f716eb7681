// The mesher after the image stages (thesis §5.2 and the sliver removal of issue 13): the
// adaptation loop (mesh/adapt.hpp), then the sliver removal (mesh/improve.hpp), timed as the
// stages "adaptation" and "sliver removal". The callers (the pipeline's adapted_mesh_stage,
// `vseg mesh`, mesh_labels) all run this.
//
// With params.max_vertices = N the adaptation grows the mesh to N +-10 %; the sliver removal
// then changes the count (contractions remove vertices, insertions add at most a tenth), so
// when the final mesh misses N by more than 10 % one more round runs with the adaptation's
// target scaled by N / (final count), and the round nearer to N is kept.
#pragma once
#include "core/mesh.hpp"
#include "delaunay/triangulation.hpp"
#include "mesh/adapt.hpp"
#include "mesh/improve.hpp"
#include "mesh/params.hpp"
#include "volume/canny3d.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct MesherResult {
  AdaptResult adapt;      // of the round kept
  ImproveResult slivers;  // of the round kept
  TetMesh mesh;           // the final mesh (no cell fields)
  int rounds = 1;         // 2 when the vertex count was corrected
};

// h, edges, corners and params as for adapt_mesh; `grid` is the image grid (its box is the
// domain). initial: the triangulation to start from (the candidates of initial_mesh for this
// h), or nullptr to build it. On an oblique grid (direction not the identity) the mesher runs
// in the grid's own frame, where the box is axis-aligned and its faces exact planes, and the
// mesh is mapped back to world mm (a rigid map: the same tets and angles); `initial` is then
// not used, and adapt.tri stays in that frame.
// sliver_removal false: the mesh as the adaptation loop left it (Delaunay), for a caller that
// removes the slivers later against other surfaces (remove_slivers_on_grid: `vseg run` does,
// against the interfaces of the segmentation); the vertex target is then judged on it.
MesherResult run_mesher(const Triangulation* initial, const Grid& grid, const Volume<float>& h,
                        const CannyResult& edges, const Points& corners, const MeshParams& params, int threads = 0,
                        bool sliver_removal = true);

// The mesher's sliver removal (remove_slivers, mesh/improve.hpp) of a mesh of `grid`'s box
// against the surfaces sampled by `surfaces` (positions and normals, world mm: an image's
// edges, or label_interface_points of a labelled mesh). On an oblique grid it runs in the
// grid's frame, as run_mesher does, and maps the mesh back. max_vertices: the vertex target
// (MeshParams::max_vertices; 0: none), whose insertions stop 9% above it.
// surface: remove_slivers'.
ImproveResult remove_slivers_on_grid(TetMesh& mesh, const Grid& grid, const CannyResult& surfaces,
                                     std::uint64_t max_vertices = 0,
                                     const SurfaceTriangles* surface = nullptr);

}  // namespace vseg
