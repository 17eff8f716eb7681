// Meshing already segmented data (thesis §6.3, Fig. 6.6): the input is a label image, its
// "edges" are the interfaces between labels, and every tet of the adapted mesh takes the
// majority label of the voxel centres it holds.
//
//   label_interfaces   edge voxels = voxels with a 6-neighbour of another label. A hard label
//                      image puts the interface on the voxel faces, so a voxel's sub-voxel
//                      edge position is the average of the face centres it shares with
//                      differently labelled neighbours, and its normal the (normalised) sum
//                      of the directions to them (pointing out of the voxel's label).
//   mesh_labels        label_interfaces -> sizing field (eq. 4.5, 5.1) -> the adaptation
//                      and the sliver removal (mesh/mesher.hpp) -> exact rasterisation (mesh/rasterize.hpp) -> per-tet majority label
//                      (nearest voxel for tets that hold no centre) -> the label volume of
//                      the mesh on the input grid -> one closed surface per label
//                      (mesh/region_surface.hpp).
#pragma once
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"
#include "mesh/adapt.hpp"
#include "mesh/improve.hpp"
#include "mesh/params.hpp"
#include "mesh/region_surface.hpp"
#include "volume/canny3d.hpp"
#include "volume/volume.hpp"

namespace vseg {

// The label interfaces as edges (CannyResult layout: mask, sorted voxel list, positions,
// unit normals, magnitude 1). Throws Error when the image holds a single label.
CannyResult label_interfaces(const Volume<std::int32_t>& labels);

struct LabelledMesh {
  AdaptResult adapt;
  ImproveResult slivers;              // the sliver removal after the adaptation
  int mesher_rounds = 1;              // run_mesher's rounds (2: the vertex count corrected)
  TetMesh mesh;                       // region = the tet's label
  std::size_t tets_from_nearest = 0;  // tets that hold no voxel centre (label of the nearest voxel)
  Volume<std::int32_t> rasterised;    // the mesh's labels on the input grid
  std::vector<RegionSurface> surfaces;  // one per label, ascending
};

LabelledMesh mesh_labels(const Volume<std::int32_t>& labels, const MeshParams& params, int threads = 0);

}  // namespace vseg
