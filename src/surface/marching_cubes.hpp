// Marching cubes: the iso-surface {v = iso} of a volume as a closed triangle mesh in mm.
//
// Inside is v > iso (NaN counts as outside). One vertex per grid edge whose end points lie
// on different sides, placed by linear interpolation and shared by every cube around that
// edge (the mesh is welded by construction). Faces with an ambiguous pattern (inside corners
// on one diagonal, outside on the other) are resolved by the asymptotic decider: the inside
// corners are joined across the face iff the bilinear saddle value is inside, i.e.
//     (a_in1 * a_in2) > (a_out1 * a_out2),   a = v - iso,
// which depends only on the four face values, so the two cubes sharing a face always agree.
// The surface inside each cube is traced as closed loops of face segments and each loop is
// fan-triangulated; with consistent face decisions the output is a watertight 2-manifold for
// any object that does not touch the volume border. Triangles are counter-clockwise seen
// from outside (normals point from inside to outside).
#pragma once
#include "core/mesh.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct MarchingCubesStats {
  std::size_t active_cubes = 0;     // cubes with a crossing
  std::size_t ambiguous_faces = 0;  // face decisions taken by the asymptotic decider
};

// Returns vertices in world mm (Grid::index_to_world), triangles 3 * #F. OpenMP over slices;
// the output is identical for any thread count.
TriMesh marching_cubes(const Volume<float>& volume, float iso, MarchingCubesStats* stats = nullptr);

// As above, with the volume surrounded by one layer of outside voxels, so objects cut by the
// border of the field of view (a head CT's skull) still give closed surfaces: the cut is
// capped at the centres of the border voxels.
TriMesh marching_cubes_closed(const Volume<float>& volume, float iso, MarchingCubesStats* stats = nullptr);

}  // namespace vseg
