// Region surfaces of a labelled tetrahedral mesh: for each label L, the closed triangle
// surface of the region R_L = {tets labelled L} (thesis §5.3, "Surface Extraction": the
// tetrahedra are traversed for the faces between two different regions; the same step ends
// the meshing of pre-segmented data, Fig. 6.6).
//
// What is extracted. The mesh tessellates the image box and every tet carries one label.
// The surface of R_L consists of
//   - interface faces: a face of a tet labelled L whose neighbour has another label, and
//   - hull faces: a face of a tet labelled L on the mesh hull (the box), so that a region
//     cut by the box is closed by the box, as marching_cubes_closed closes a skull.
// Each face is output once per side: an interface face between L and K appears in the
// surface of L and, reversed, in the surface of K. Faces are the mesh's own triangles and
// vertices are the mesh's own points (no new positions).
//
// Orientation. A face is taken from the tet of R_L it bounds, in that tet's outward order
// (kTetFace, tet_adjacency.hpp), so for positively oriented tets (core/mesh.hpp) every
// face is counter-clockwise seen from outside R_L: the right-hand-rule normal points out
// of the region. Then, by the divergence theorem, the surface's signed volume equals the
// volume of R_L (the tests check this to 1e-9).
//
// Welding and manifold repair. Vertices are renumbered compactly per surface, in order of
// first use by the faces; mesh_vertex maps them back to mesh ids. The boundary of a union of
// tets is always a closed, consistently oriented surface in the sense that every edge is
// used equally often in both directions; it fails to be a 2-manifold only where R_L is
// pinched:
//   - at an edge around which the tets alternate between R_L and other labels more than
//     once (two tets of L touching only along that edge: 4 or more surface faces on it), and
//   - at a vertex where R_L touches itself (two tets of L sharing only that vertex: the
//     surface faces around it form several fans instead of one disk).
// Such a surface is made a 2-manifold by cutting it apart there, without moving anything:
//   1. Edges. Around an edge the faces of the surface alternate between leaving and entering
//      R_L. Each face is glued to the face reached by rotating about the edge through the
//      tets of R_L (the other side of the same wedge of R_L), found by walking the tet ring
//      of the edge with the adjacency. On a manifold edge this is the only other face; on a
//      pinched edge it separates the pieces of R_L that only touch along the edge.
//   2. Vertices. With every edge glued, the faces around a mesh vertex fall into cycles
//      (umbrellas: face -> the face glued across its edge leaving the vertex). Each umbrella
//      becomes its own surface vertex: a pinched vertex is duplicated once per umbrella.
//   3. Where R_L is the complement of a pinch (its surface wraps two cavities that touch
//      along an edge, e.g. the label-0 side of the two-tet bowtie), the gluing of step 1
//      joins the two cavities into one umbrella that passes the edge twice, which as a
//      triangle mesh would again be an edge with four faces. The half-edges of each surface
//      are sorted by mesh edge; on an edge glued more than once, two gluings between the same
//      two umbrellas are swapped (each now joins faces of one cavity). This splits the
//      umbrellas at both ends of the edge, which get new vertices (numbered after the
//      others), so the cavities come apart. Swaps only ever split umbrellas, so this ends.
// The result is a closed, oriented 2-manifold triangle mesh (every edge in exactly two faces,
// every vertex one disk), possibly with several components; coordinates are shared by the
// copies of a split vertex. RegionSurfaceStats counts the pinched edges, the split vertices,
// the copies added and the swaps.
//
// Cost: tet_adjacency (O(#T + #V)), one pass over the 4 #T faces, one walk through the tet
// ring of each surface edge (about half of its ~5 tets for a Delaunay mesh), one pass over
// the corners for the umbrellas and one sort of each surface's edges: O(#T + #F log #F).
// OpenMP over tets, faces and surfaces; the umbrellas of one surface are numbered by one
// thread, in face order, which makes the output independent of the thread count. Scratch
// memory: ~ 4 bytes per tet face, ~ 40 bytes per surface face, 8 bytes per mesh vertex and
// thread. Measured figures: paper/bench_mesh_surface_*.txt
// (tools/bench/bench_mesh_surface.cpp).
//
// interface_surface gives the faces between two labels only, oriented out of the first;
// it is generally open (its boundary is where a third label or the box meets both) and
// is only welded, not repaired.
#pragma once
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "core/mesh.hpp"
#include "mesh/tet_adjacency.hpp"
#include "mesh/move_constraints.hpp"
#include "volume/canny3d.hpp"

namespace vseg {

// face_label of a hull face: the region meets the box there, no other label.
inline constexpr std::int32_t kHullLabel = std::numeric_limits<std::int32_t>::min();

struct RegionSurface {
  std::int32_t label = 0;
  // Closed oriented 2-manifold (see above). face_label[f]: the label on the other side of
  // face f, kHullLabel for a box face (drop those faces to get the surface without the box).
  TriMesh mesh;
  std::vector<std::uint32_t> mesh_vertex;  // #points: the TetMesh vertex each point is (copies repeat it)
  std::vector<std::uint32_t> face_tet;     // #faces: 4 t + i, face i of tet t (the tet labelled `label`)
};

struct RegionSurfaceOptions {
  // Labels to extract, in output order; empty: every label present, ascending. A label
  // listed but absent gives an empty surface; listing one twice is an error.
  std::vector<std::int32_t> labels;
};

struct RegionSurfaceStats {
  std::size_t surfaces = 0;
  std::size_t faces = 0;                 // over all surfaces
  std::size_t hull_faces = 0;            // of those, on the box
  std::size_t nonmanifold_edges = 0;     // (surface, mesh edge) pairs with more than two faces,
                                         // counted on the output (an edge glued more than once)
  std::size_t nonmanifold_vertices = 0;  // (surface, mesh vertex) pairs with several umbrellas
  std::size_t vertex_copies = 0;         // surface vertices beyond one per (surface, mesh vertex)
  std::size_t edge_swaps = 0;            // step 3 swaps
  double seconds_faces = 0;              // selecting and ordering the surface faces
  double seconds_gluing = 0;             // step 1 (edge walks) and step 3
  double seconds_vertices = 0;           // step 2 and writing the meshes
};

// Surfaces of the regions given by labels[t] (#T values) over a mesh and its adjacency.
// Throws vseg::Error when the sizes disagree or options.labels repeats a label.
std::vector<RegionSurface> region_surfaces(const TetMesh& mesh, const TetAdjacency& adjacency,
                                           std::span<const std::int32_t> labels,
                                           const RegionSurfaceOptions& options = {},
                                           RegionSurfaceStats* stats = nullptr);
// Same with labels = mesh.region and the adjacency built here.
std::vector<RegionSurface> region_surfaces(const TetMesh& mesh, const RegionSurfaceOptions& options = {},
                                           RegionSurfaceStats* stats = nullptr);

// The interfaces between differently labelled tets as surface samples for the sliver removal
// (remove_slivers_on_grid, mesh/mesher.hpp), in CannyResult's layout: position = every vertex
// on such a face, once, ascending vertex id; normal = the sum of its interface faces' area
// normals, each oriented towards the tet of the larger label, normalised (a vertex where
// three labels meet gets a compromise). edges, voxel and magnitude stay empty. Hull faces are
// no interface. Throws vseg::Error when the sizes disagree.
struct LabelInterfacePoints {
  CannyResult points;
  std::vector<std::uint32_t> vertex;  // the mesh vertex of each point
  SurfaceTriangles surface;           // the interface triangles (3 point ids each); pinned: the
                                      // points on faces of several label pairs
};
LabelInterfacePoints label_interface_points(const TetMesh& mesh, const TetAdjacency& adjacency,
                                            std::span<const std::int32_t> labels);

// The faces between a tet labelled a and a tet labelled b, oriented out of region a (each
// such triangle once), welded as above; face_label is b. Throws vseg::Error if a == b.
RegionSurface interface_surface(const TetMesh& mesh, const TetAdjacency& adjacency,
                                std::span<const std::int32_t> labels, std::int32_t a, std::int32_t b);

}  // namespace vseg
