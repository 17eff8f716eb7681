// The control space H(Omega) as a function of any point, and the edge length in its metric
// [thesis ch. 4, eq. 4.1]. Shared by every kernel of the iterative adaptation (5.2):
// edge splitting, the filter of new points, the variational step.
//
// Sampling of h (the sizing volume, ControlSpace::h, mm): trilinear interpolation in index
// space, clamped. With q = world_to_index(P) (voxel-centre convention, volume/volume.hpp),
//   q_a <- min(max(q_a, 0), n_a - 1)       for each axis a  (outside the grid: the value of
//                                           the nearest border voxel, extended constantly)
//   h(P) = sum over the 8 voxels c around q of  w_c h_c,  w_c = prod_a (1 - |q_a - c_a|)
// so h is continuous, exact at voxel centres and reproduces any field that is linear in
// each index coordinate (tests rely on that). A corner with zero weight is not read, so an
// infinite h (a volume without edges) only affects points within one voxel of it; the
// result is max(h(P), h_floor): a NaN sample gives h_floor, and h_floor > 0 keeps 1/h
// finite (ControlSpace::h is >= L_min already; the floor protects raw fields).
//
// Eq. 4.1, the length of AB in the control-space metric:
//   l_H(AB) = ||AB|| (1/h(A) + 1/h(B)) / 2
// an edge of real length h in a field of constant h has l_H = 1: the adaptation aims at
// edges of unit control length.
#pragma once
#include <limits>

#include "core/vec3.hpp"
#include "volume/volume.hpp"

namespace vseg {

class SizingSampler {
 public:
  // Keeps a reference to h (it must outlive the sampler). h_floor: the smallest value
  // returned (mm, > 0). Throws Error for an empty volume or h_floor <= 0.
  explicit SizingSampler(const Volume<float>& h, double h_floor = 1e-3);

  double operator()(Vec3 p) const;
  // The largest voxel value (+inf if any is infinite): an upper bound of operator()
  // everywhere, used to bound radius queries in the control metric.
  double max_h() const { return max_h_; }
  double h_floor() const { return floor_; }
  const Grid& grid() const { return *h_; }

 private:
  const Volume<float>* h_;
  Mat3 to_index_;  // inverse of Grid::index_to_world_matrix()
  double floor_;
  double max_h_ = 0;
};

// Eq. 4.1 with the sizes at the endpoints given.
inline double control_length(Vec3 a, Vec3 b, double ha, double hb) {
  return norm(b - a) * (1.0 / ha + 1.0 / hb) * 0.5;
}
// Eq. 4.1 with h sampled at A and B.
inline double control_length(const SizingSampler& h, Vec3 a, Vec3 b) {
  return control_length(a, b, h(a), h(b));
}

}  // namespace vseg
