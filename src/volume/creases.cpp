// Crease points (header): two families of edge normals, a least-squares plane per family,
// the point of the planes' intersection line nearest the edge point.
#include "volume/creases.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/error.hpp"
#include "spatial/kdtree.hpp"
#include "volume/corner_refine.hpp"

namespace vseg {

namespace {

constexpr double kDegree = 3.14159265358979323846 / 180;

// A family's plane n . x = d from the positions of its points (step 2 of the header),
// trimmed; false when it has too few points or its normal is not its points' normal.
bool fit_plane(std::vector<Vec3>& pts, Vec3 mean_normal, double trim, std::size_t min_points, double min_kept,
               double min_width, Vec3& n, double& d) {
  const double start = double(pts.size());
  for (int round = 0; round < 4; ++round) {
    if (pts.size() < min_points) return false;
    Vec3 c{0, 0, 0};
    for (Vec3 x : pts) c = c + x;
    c = c / double(pts.size());
    double m[6] = {0, 0, 0, 0, 0, 0};
    for (Vec3 x : pts) add_outer(m, x - c);
    double lambda[3], v[3][3];
    sym3_eigen(m, lambda, v);
    // Points along one line (a row of edge points beside the crease) leave the plane's
    // normal undetermined: the family must be as wide as it is long, within a factor.
    if (!(lambda[1] >= min_width * min_width * double(pts.size()))) return false;
    n = Vec3{v[0][2], v[1][2], v[2][2]};
    if (dot(n, mean_normal) < 0) n = -1.0 * n;
    d = dot(n, c);
    if (round == 3) break;  // refitted three times: take it as it is
    const std::size_t before = pts.size();
    pts.erase(std::remove_if(pts.begin(), pts.end(), [&](Vec3 x) { return std::fabs(dot(n, x) - d) > trim; }),
              pts.end());
    if (pts.size() == before) break;
  }
  return pts.size() >= min_points && double(pts.size()) >= min_kept * start &&
         dot(n, mean_normal) >= std::cos(25 * kDegree);
}

}  // namespace

Points crease_points(const CannyResult& edges, const Grid& grid, const CreaseParams& p, CreaseStats* stats) {
  if (!(p.radius_voxels > 0) || !(p.min_spread >= 0 && p.min_spread <= 1) || !(p.max_flat >= 0 && p.max_flat <= 1) ||
      !(p.trim_voxels > 0) || p.min_points < 3 || !(p.min_kept >= 0 && p.min_kept <= 1) || !(p.min_angle_deg >= 0 && p.min_angle_deg < p.max_angle_deg) ||
      !(p.max_angle_deg <= 180) || !(p.max_offset_voxels > 0))
    throw Error("crease_points: parameters out of range");
  const std::size_t n = edges.position.size();
  if (edges.normal.size() != n) throw Error("crease_points: positions and normals differ in number");
  const double voxel = std::min({grid.spacing.x, grid.spacing.y, grid.spacing.z});
  const double radius = p.radius_voxels * voxel, trim = p.trim_voxels * voxel, reach = p.max_offset_voxels * voxel;
  const double width = 0.3 * voxel;  // rms spread of a family's points across its long axis, at least
  const double cos_min = std::cos(p.min_angle_deg * kDegree), cos_max = std::cos(p.max_angle_deg * kDegree);
  Points found;
  if (stats) *stats = {0, n};
  if (n == 0) return found;
  const KdTree tree(edges.position);
  std::vector<Vec3> at(n);
  std::vector<std::uint8_t> ok(n, 0);
#pragma omp parallel
  {
    std::vector<Neighbor> near;
    std::vector<Vec3> fa, fb;
#pragma omp for schedule(dynamic, 256)
    for (std::int64_t ii = 0; ii < std::int64_t(n); ++ii) {
      const std::size_t i = std::size_t(ii);
      const Vec3 q = edges.position[i];
      tree.radius(q, radius, near);
      if (near.size() < 2 * p.min_points) continue;
      // 1. two families of normals, perpendicular to one direction
      double a[6] = {0, 0, 0, 0, 0, 0};
      for (const Neighbor& nb : near) add_outer(a, edges.normal[nb.id]);
      double lambda[3], v[3][3];
      sym3_eigen(a, lambda, v);
      if (!(lambda[1] >= p.min_spread * lambda[0]) || !(lambda[2] <= p.max_flat * lambda[0])) continue;
      // Two means of the normals, from the two most apart along e2 (the normals near the
      // crease lean towards the other face, and a split by the sign of n . e2 puts some of
      // them in the wrong family when one face has more points).
      const Vec3 e2{v[0][1], v[1][1], v[2][1]};
      Vec3 ca = edges.normal[near.front().id], cb = ca;
      for (const Neighbor& nb : near) {
        const Vec3 m = edges.normal[nb.id];
        if (dot(m, e2) > dot(ca, e2)) ca = m;
        if (dot(m, e2) < dot(cb, e2)) cb = m;
      }
      Vec3 sum_a{0, 0, 0}, sum_b{0, 0, 0};
      for (int round = 0; round < 4; ++round) {
        sum_a = sum_b = Vec3{0, 0, 0};
        fa.clear(), fb.clear();
        for (const Neighbor& nb : near) {
          const Vec3 m = edges.normal[nb.id];
          if (dot(m, ca) >= dot(m, cb)) {
            sum_a = sum_a + m, fa.push_back(edges.position[nb.id]);
          } else {
            sum_b = sum_b + m, fb.push_back(edges.position[nb.id]);
          }
        }
        if (!(norm(sum_a) > 0) || !(norm(sum_b) > 0)) break;
        ca = sum_a / norm(sum_a), cb = sum_b / norm(sum_b);
      }
      if (!(norm(sum_a) > 0) || !(norm(sum_b) > 0)) continue;
      // 2. a plane per family
      Vec3 na, nb;
      double da = 0, db = 0;
      if (!fit_plane(fa, sum_a / norm(sum_a), trim, p.min_points, p.min_kept, width, na, da) ||
          !fit_plane(fb, sum_b / norm(sum_b), trim, p.min_points, p.min_kept, width, nb, db))
        continue;
      // 3. their intersection line, its point nearest q
      const double c = dot(na, nb);
      if (c > cos_min || c < cos_max) continue;
      const double ra = da - dot(na, q), rb = db - dot(nb, q), det = 1 - c * c;
      const Vec3 x = q + ((ra - c * rb) / det) * na + ((rb - c * ra) / det) * nb;
      if (!(norm(x - q) <= reach)) continue;
      at[i] = x, ok[i] = 1;
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (ok[i]) found.push_back(at[i]);
  if (stats) stats->points = found.size();
  return found;
}

}  // namespace vseg
