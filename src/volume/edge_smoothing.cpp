// Edge point smoothing by a moving least-squares quadric (edge_smoothing.hpp).
#include "volume/edge_smoothing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/error.hpp"
#include "spatial/kdtree.hpp"

namespace vseg {

namespace {

constexpr int kTerms = 6;  // 1, u, v, u^2, uv, v^2

// Solves the symmetric kTerms x kTerms system m x = r by Gaussian elimination with partial
// pivoting; false when a pivot is below `tiny` (the neighbours do not determine the quadric).
bool solve(double m[kTerms][kTerms], double r[kTerms], double tiny) {
  for (int c = 0; c < kTerms; ++c) {
    int best = c;
    for (int i = c + 1; i < kTerms; ++i)
      if (std::fabs(m[i][c]) > std::fabs(m[best][c])) best = i;
    if (!(std::fabs(m[best][c]) > tiny)) return false;
    if (best != c) {
      for (int j = 0; j < kTerms; ++j) std::swap(m[c][j], m[best][j]);
      std::swap(r[c], r[best]);
    }
    for (int i = c + 1; i < kTerms; ++i) {
      const double f = m[i][c] / m[c][c];
      for (int j = c; j < kTerms; ++j) m[i][j] -= f * m[c][j];
      r[i] -= f * r[c];
    }
  }
  for (int c = kTerms - 1; c >= 0; --c) {
    double s = r[c];
    for (int j = c + 1; j < kTerms; ++j) s -= m[c][j] * r[j];
    r[c] = s / m[c][c];
  }
  return true;
}

}  // namespace

double quadric_offset(Vec3 p, Vec3 n, const Vec3* q, std::size_t k, double radius) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // A frame (t1, t2, n): t1 perpendicular to n and to the axis n is least aligned with.
  const Vec3 helper = std::fabs(n.x) <= std::fabs(n.y) && std::fabs(n.x) <= std::fabs(n.z) ? Vec3{1, 0, 0}
                      : std::fabs(n.y) <= std::fabs(n.z)                                   ? Vec3{0, 1, 0}
                                                                                           : Vec3{0, 0, 1};
  Vec3 t1 = cross(n, helper);
  t1 = t1 / norm(t1);
  const Vec3 t2 = cross(n, t1);
  // The normal equations of the weighted fit, in units of the radius (well scaled).
  double m[kTerms][kTerms] = {}, r[kTerms] = {};
  const double inv = 1 / radius;
  for (std::size_t i = 0; i < k; ++i) {
    const Vec3 d = (q[i] - p) * inv;
    const double s = 1 - norm2(d);
    if (!(s > 0)) continue;
    const double w = s * s;
    const double u = dot(d, t1), v = dot(d, t2), h = dot(d, n);
    const double f[kTerms] = {1, u, v, u * u, u * v, v * v};
    for (int a = 0; a < kTerms; ++a) {
      for (int b = a; b < kTerms; ++b) m[a][b] += w * f[a] * f[b];
      r[a] += w * f[a] * h;
    }
  }
  for (int a = 0; a < kTerms; ++a)
    for (int b = 0; b < a; ++b) m[a][b] = m[b][a];
  // The weights sum to m[0][0]; a pivot below 1e-9 of it leaves a direction undetermined.
  if (!(m[0][0] > 0) || !solve(m, r, 1e-9 * m[0][0])) return nan;
  return r[0] * radius;
}

EdgeSmoothingStats smooth_edge_points(CannyResult& edges, const EdgeSmoothingParams& params) {
  if (!(params.radius_voxels > 0) || !(params.max_shift_voxels >= 0) || !(params.max_angle_deg >= 0))
    throw Error("smooth_edge_points: radius, angle and shift must be positive");
  EdgeSmoothingStats st;
  const std::size_t n = edges.position.size();
  if (n == 0) return st;
  const Vec3 s = edges.edges.spacing;
  const double voxel = std::cbrt(s.x * s.y * s.z);
  const double radius = params.radius_voxels * voxel;
  const double max_shift = params.max_shift_voxels * std::min({s.x, s.y, s.z});
  const double cos_max = std::cos(params.max_angle_deg * 3.14159265358979323846 / 180);
  // Every fit reads the unmoved positions: the moves are applied after the loop.
  const KdTree tree(edges.position);
  const Points& before = edges.position;
  std::vector<double> shift(n, 0);
#pragma omp parallel
  {
    std::vector<Neighbor> near;
    std::vector<Vec3> q;
#pragma omp for schedule(dynamic, 256)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 p = before[i], nrm = edges.normal[i];
      tree.radius(p, radius, near);
      q.clear();
      for (const Neighbor& nb : near)
        if (dot(edges.normal[nb.id], nrm) >= cos_max) q.push_back(before[nb.id]);
      if (q.size() < params.min_neighbours) continue;
      const double a = quadric_offset(p, nrm, q.data(), q.size(), radius);
      if (!(std::fabs(a) <= max_shift)) continue;
      shift[i] = a;
    }
  }
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (shift[i] == 0) {
      ++st.kept;
      continue;
    }
    // Kept inside the image box, like the detector's positions (edge_level.cpp).
    edges.position.set(i, edges.edges.clamp_to_box(edges.position[i] + edges.normal[i] * shift[i]));
    ++st.moved;
    sum += std::fabs(shift[i]);
  }
  st.mean_shift_mm = st.moved ? sum / double(st.moved) : 0;
  return st;
}

}  // namespace vseg
