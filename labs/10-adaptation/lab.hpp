// Lab 10: one adaptation round of the mesher: edge splitting by eq. 4.1-4.3 and the eq. 4.4
// relocation, visualised on a 2-D slice (labs/10-adaptation/README.md).
//
// Legend: h the control space, sampled by vseg::SizingSampler (mesh/sizing_sampler.hpp:
// trilinear, clamped, in mm); A, B edge end points (mm); T < 1 the subdivision threshold.
#pragma once
#include <string>
#include <vector>

#include "core/vec3.hpp"
#include "delaunay/triangulation.hpp"
#include "mesh/sizing_sampler.hpp"

namespace lab10 {

// Step 1: eq. 4.1, l_H(AB) = |AB| (1/h(A) + 1/h(B)) / 2.
double control_length(const vseg::SizingSampler& h, vseg::Vec3 a, vseg::Vec3 b);

// Step 2: eq. 4.2-4.3 with the engine's rules (mesh/edge_split.hpp, split_edge):
//  - subdivide: a (sub-)edge PQ with l_H(PQ) >= T and depth < max_depth is cut at its midpoint
//    0.5 * (P + Q), both halves tested again (left first); this gives Q_0 = A, ..., Q_n = B and
//    the control lengths l_j of the pieces Q_j Q_{j+1};
//  - S_j = l_0 + ... + l_j (summed in this order), total = S_{n-1}, k = 1 at first; for
//    j = 0, 1, ...: if S_j > k: when j > 0, stop if total - S_{j-1} < min_tail, else emit Q_j;
//    then k = floor(S_j) + 1.
// The new interior points of AB in order from A (never A or B).
std::vector<vseg::Vec3> split_edge(const vseg::SizingSampler& h, vseg::Vec3 a, vseg::Vec3 b, double T = 0.1,
                                   double min_tail = 0.5, int max_depth = 20);

// Step 3: eq. 4.4 for every vertex (3 #V coordinates, Triangulation::xyz layout):
//   X*_i = sum_j |T_j| / h^3(G_j) c_j  /  sum_j |T_j| / h^3(G_j)
// over the finite tets T_j around vertex i, G_j the centroid, c_j the circumcentre. Hull
// vertices (corners of a ghost tet) and vertices not inserted keep their position.
std::vector<double> odt_targets(const vseg::Triangulation& tri, const vseg::SizingSampler& h);

// Step 4: one round: split every finite edge (step 2), keep the candidates that
// vseg::filter_new_points keeps (L_min, min_control), insert them, then move every vertex to
// its eq. 4.4 target (Triangulation::relocate), a target outside the box of h's grid pulled
// back onto it first (clamped in index space: eq. 4.4 averages circumcentres, and those of the
// flat tets along the box's faces lie outside it; the engine's loop does the same,
// clamp_to_box in mesh/adapt.cpp). Returns the number of points inserted.
struct RoundParams {
  double T = 0.1, min_tail = 0.5;  // step 2
  double L_min = 1.5, min_control = 0.5;  // the filter
};
std::size_t adaptation_round(vseg::Triangulation& tri, const vseg::SizingSampler& h, const RoundParams& p = {});

// Step 5: the cut of the finite tets by the plane z = z0: one convex polygon (3 or 4 points,
// counter-clockwise seen from +z) per tet that the plane crosses with non-zero area; with
// `tets`, also the tet slot of each polygon.
std::vector<std::vector<vseg::Vec3>> slice_polygons(const vseg::Triangulation& tri, double z0,
                                                    std::vector<vseg::TetId>* tets = nullptr);
// ... written as an SVG picture (x right, y down), one <polygon> element per polygon, filled
// by the colour of `value[i]` on a blue (0) - white (1) - red (2) scale. Throws on I/O errors.
void write_slice_svg(const std::string& path, const std::vector<std::vector<vseg::Vec3>>& polygons,
                     const std::vector<double>& value, double mm_per_px = 0.1);

}  // namespace lab10
