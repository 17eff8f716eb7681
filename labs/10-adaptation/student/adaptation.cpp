// Lab 10, your file (labs/10-adaptation/README.md). Allowed: SizingSampler, Triangulation
// (insert_points, relocate, edges, the tet arrays), vseg::filter_new_points and vseg::KdTree.
// Not allowed: the engine's split_edge, split_mesh_edges, odt_targets. Call your functions
// qualified (lab10::control_length): the engine's of the same name are found by ADL on vseg::Vec3.
#include <cmath>
#include <fstream>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"
#include "mesh/edge_split.hpp"
#include "spatial/kdtree.hpp"

namespace lab10 {

double control_length(const vseg::SizingSampler& h, vseg::Vec3 a, vseg::Vec3 b) {
  (void)h, (void)a, (void)b;
  throw lab::NotImplemented("control_length");
}

// Recursive subdivision into Q_j and l_j, then the running sum (lab.hpp has the exact rule).
std::vector<vseg::Vec3> split_edge(const vseg::SizingSampler& h, vseg::Vec3 a, vseg::Vec3 b, double T, double min_tail,
                                   int max_depth) {
  (void)h, (void)a, (void)b, (void)T, (void)min_tail, (void)max_depth;
  throw lab::NotImplemented("split_edge");
}

// Per finite tet (tri.tet_v, tri.is_live, tri.is_ghost): d_a = p_a - p_0, D = d_1 . (d_2 x d_3)
// = 6 |T|, N = |d_1|^2 (d_2 x d_3) + |d_2|^2 (d_3 x d_1) + |d_3|^2 (d_1 x d_2), c = p_0 + N / (2D);
// add w = |T| / h^3(G) and w c to each of its 4 corners.
std::vector<double> odt_targets(const vseg::Triangulation& tri, const vseg::SizingSampler& h) {
  (void)tri, (void)h;
  throw lab::NotImplemented("odt_targets");
}

// tri.edges(), split_edge per edge into one Points list, filter_new_points with a KdTree over
// the current vertices, insert_points, odt_targets, clamp the targets to h.grid()'s box (in
// index space: Grid::world_to_index / index_to_world), relocate every inserted vertex.
std::size_t adaptation_round(vseg::Triangulation& tri, const vseg::SizingSampler& h, const RoundParams& p) {
  (void)tri, (void)h, (void)p;
  throw lab::NotImplemented("adaptation_round");
}

// Per finite tet: the points where its 6 edges cross z = z0 (end points exactly on the plane
// count once), sorted by angle around their centroid.
std::vector<std::vector<vseg::Vec3>> slice_polygons(const vseg::Triangulation& tri, double z0,
                                                    std::vector<vseg::TetId>* tets) {
  (void)tri, (void)z0, (void)tets;
  throw lab::NotImplemented("slice_polygons");
}

void write_slice_svg(const std::string& path, const std::vector<std::vector<vseg::Vec3>>& polygons,
                     const std::vector<double>& value, double mm_per_px) {
  (void)path, (void)polygons, (void)value, (void)mm_per_px;
  throw lab::NotImplemented("write_slice_svg");
}

}  // namespace lab10
