// Corner points onto the tangent planes of their edge points (corner_refine.hpp).
#include "volume/corner_refine.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "spatial/kdtree.hpp"

namespace vseg {

void sym3_eigen(const double a[6], double lambda[3], double v[3][3]) {
  double m[3][3] = {{a[0], a[3], a[4]}, {a[3], a[1], a[5]}, {a[4], a[5], a[2]}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v[r][c] = r == c ? 1.0 : 0.0;
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = m[0][1] * m[0][1] + m[0][2] * m[0][2] + m[1][2] * m[1][2];
    const double diag = m[0][0] * m[0][0] + m[1][1] * m[1][1] + m[2][2] * m[2][2];
    if (!(off > 1e-30 * diag)) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (m[p][q] == 0) continue;
        // The rotation in the (p, q) plane that zeroes m[p][q].
        const double theta = (m[q][q] - m[p][p]) / (2 * m[p][q]);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 3; ++k) {  // m <- J^T m J
          const double mkp = m[k][p], mkq = m[k][q];
          m[k][p] = c * mkp - s * mkq, m[k][q] = s * mkp + c * mkq;
        }
        for (int k = 0; k < 3; ++k) {
          const double mpk = m[p][k], mqk = m[q][k];
          m[p][k] = c * mpk - s * mqk, m[q][k] = s * mpk + c * mqk;
        }
        for (int k = 0; k < 3; ++k) {  // v <- v J
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq, v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int x, int y) { return m[x][x] > m[y][y]; });
  double w[3][3];
  for (int k = 0; k < 3; ++k) {
    lambda[k] = m[order[k]][order[k]];
    for (int r = 0; r < 3; ++r) w[r][k] = v[r][order[k]];
  }
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) v[r][k] = w[r][k];
}

CornerRefineStats refine_corners(Points& corners, const CannyResult& edges, const Grid& grid, const CornerRefineParams& prm) {
  const Vec3 spacing = grid.spacing;
  CornerRefineStats st;
  const std::size_t nc = corners.size();
  if (nc == 0) return st;
  const double h = std::min({spacing.x, spacing.y, spacing.z}), hmax = std::max({spacing.x, spacing.y, spacing.z});
  const double radius = prm.radius_voxels * h, max_move = prm.max_move_voxels * hmax;
  if (edges.position.size() < 3) {
    st.kept = nc;
    return st;
  }
  const KdTree tree(edges.position);
  std::vector<Vec3> moved(nc);
  std::vector<std::uint8_t> on_plane(nc, 0);
#pragma omp parallel
  {
    std::vector<Neighbor> near;
#pragma omp for schedule(static)
    for (std::int64_t i = 0; i < std::int64_t(nc); ++i) {
      const Vec3 c = corners[std::size_t(i)];
      moved[std::size_t(i)] = c;
      tree.radius(c, radius, near);
      if (near.size() < 3) continue;
      double a[6] = {0, 0, 0, 0, 0, 0};
      Vec3 r{0, 0, 0};  // g - A c = sum n (n . (p - c))
      for (const Neighbor& nb : near) {
        const Vec3 n = edges.normal[nb.id], p = edges.position[nb.id];
        add_outer(a, n);
        r = r + dot(n, p - c) * n;
      }
      double lambda[3], v[3][3];
      sym3_eigen(a, lambda, v);
      if (!(lambda[0] > 0)) continue;
      // A smooth patch: one family of normals (the others' spread below planar_ratio).
      if (!(lambda[1] <= prm.planar_ratio * lambda[0])) continue;
      const Vec3 e{v[0][0], v[1][0], v[2][0]};
      const Vec3 x = c + (dot(e, r) / lambda[0]) * e;
      if (!(norm(x - c) <= max_move)) continue;
      const Vec3 q = grid.world_to_index(x);
      bool inside = true;
      for (int ax = 0; ax < 3; ++ax) inside = inside && q[ax] >= 0 && q[ax] <= double(grid.dims[std::size_t(ax)] - 1);
      if (!inside) continue;
      moved[std::size_t(i)] = x;
      on_plane[std::size_t(i)] = 1;
    }
  }
  double sum = 0;
  for (std::size_t i = 0; i < nc; ++i) {
    if (!on_plane[i]) {
      ++st.kept;
      continue;
    }
    ++st.moved;
    sum += norm(moved[i] - corners[i]);
    corners.set(i, moved[i]);
  }
  if (st.moved) st.mean_move_mm = sum / double(st.moved);
  return st;
}

}  // namespace vseg
