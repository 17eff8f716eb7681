// The two filters the thesis applies to surfaces extracted from a segmented mesh [§5.3,
// "Surface Extraction", Fig. 5.6]: small isolated parts removed, sharp spikes removed.
//
// Parts. The connected components of the surface (faces joined by a shared vertex). For a
// closed oriented surface each component is a closed shell; the volume it encloses is
// |V_c|, V_c = sum over its faces of det(a, b, c) / 6 (the divergence theorem; an inner
// shell, a cavity, has V_c < 0). remove_small_parts drops every component with
// |V_c| < min_volume (mm^3) and renumbers the remaining vertices compactly in order of first
// use; what is left is still closed and oriented (whole shells are removed).
//
// Spikes. A vertex of a closed surface whose cone angle (the sum of the angles of its faces
// at it; 360 deg on a flat surface, 270 deg at a cube corner, 180 deg at the apex of one tet
// sticking out of a plane) is below max_angle is a spike: the tip of a tet or two that a
// boundary classification left standing. Each spike is moved to the centroid of its
// neighbours (the vertices sharing an edge with it), which flattens it; connectivity is
// kept, so the surface stays closed and oriented. Spikes are found on the surface as it is
// and moved together (Jacobi), for up to `passes` passes, until none is left.
//
// Pinched copies. A region surface is made a 2-manifold by giving a pinched vertex one copy
// per umbrella (mesh/region_surface.hpp); the copies share coordinates, so a format without
// connectivity (STL) welds them back into a pinch. separate_copies moves each copy of a vertex
// a fraction of its mean edge length towards the centroid of its own neighbours, inside its
// own umbrella, so the shells come apart in space as they are in connectivity.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"

namespace vseg {

struct PartsRemoved {
  std::size_t components_before = 0, components_after = 0, faces_removed = 0;
  std::vector<double> volumes;  // |V_c| of the components kept, largest first
};
// Removes the components enclosing less than max(min_volume, min_fraction x the largest
// component's volume).
PartsRemoved remove_small_parts(TriMesh& mesh, double min_volume, double min_fraction = 0);

// origin[v]: an id per surface vertex; vertices sharing an id are copies of one point. Returns
// the number of vertices moved (fraction of the mean length of their edges, e.g. 1e-3).
std::size_t separate_copies(TriMesh& mesh, const std::vector<std::uint32_t>& origin, double fraction);

// Number of vertex moves over all passes.
std::size_t remove_spikes(TriMesh& mesh, double max_angle_deg, int passes = 3);

// Cone angle (radians) of every vertex (0 for unused vertices).
std::vector<double> cone_angles(const TriMesh& mesh);

}  // namespace vseg
