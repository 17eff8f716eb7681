// Per-tet voxel statistics; see tet_features.hpp.
#include "classify/tet_features.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace vseg {

double sample_trilinear(const Volume<float>& image, Vec3 p) {
  const Grid& g = image.grid();
  const Vec3 q = g.world_to_index(p);
  const double qa[3] = {q.x, q.y, q.z};
  std::int64_t i0[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    const std::int64_t n = g.dims[std::size_t(a)];
    double c = qa[a];
    if (!(c > 0)) c = 0;  // NaN lands on voxel 0
    if (c > double(n - 1)) c = double(n - 1);
    i0[a] = std::min<std::int64_t>(std::int64_t(c), std::max<std::int64_t>(n - 2, 0));
    f[a] = c - double(i0[a]);
  }
  double s = 0;
  for (int corner = 0; corner < 8; ++corner) {
    double w = 1;
    std::int64_t idx[3];
    for (int a = 0; a < 3; ++a) {
      const int up = (corner >> a) & 1;
      w *= up ? f[a] : 1 - f[a];
      idx[a] = i0[a] + up;
    }
    if (w == 0) continue;  // also keeps an axis of one voxel from reading past its end
    s += w * double(image.data[g.index(idx[0], idx[1], idx[2])]);
  }
  return s;
}

TetFeatures tet_features(const TetVoxels& tv, const Volume<float>& image, const TetMesh& mesh,
                         std::uint32_t small_voxels) {
  const Grid& g = image.grid();
  if (tv.dims != g.dims) throw Error("tet features: the rasterisation's grid differs from the image's");
  if (tv.num_tets() != mesh.num_tets())
    throw Error("tet features: the rasterisation has " + std::to_string(tv.num_tets()) + " tets, the mesh " +
                std::to_string(mesh.num_tets()));
  if (small_voxels < 1) throw Error("tet features: small_voxels must be >= 1");
  const std::size_t T = mesh.num_tets();
  TetFeatures f;
  f.count.resize(T);
  f.mean.resize(T);
  f.variance.resize(T);
  f.min.resize(T);
  f.max.resize(T);
  f.volume_voxels.resize(T);
  f.small.resize(T);
  const double voxel_volume = g.spacing.x * g.spacing.y * g.spacing.z;
  f.voxel_volume_mm3 = voxel_volume;
  const float* img = image.data.data();
  std::size_t num_small = 0, num_empty = 0;
#pragma omp parallel for schedule(static, 4096) reduction(+ : num_small, num_empty)
  for (std::size_t t = 0; t < T; ++t) {
    const std::uint32_t* c = &mesh.tet[4 * t];
    const Vec3 p0 = mesh.points[c[0]], p1 = mesh.points[c[1]], p2 = mesh.points[c[2]], p3 = mesh.points[c[3]];
    f.volume_voxels[t] = std::abs(dot(cross(p1 - p0, p2 - p0), p3 - p0)) / 6.0 / voxel_volume;
    const std::uint64_t b = tv.begin[t], e = tv.begin[t + 1];
    const std::uint32_t n = std::uint32_t(e - b);
    f.count[t] = n;
    if (n == 0) {
      const double v = sample_trilinear(image, (p0 + p1 + p2 + p3) * 0.25);
      f.mean[t] = f.min[t] = f.max[t] = v;
      f.variance[t] = 0;
      ++num_empty;
    } else {
      double mu = 0, m2 = 0, lo = 1e300, hi = -1e300;
      std::uint32_t k = 0;
      for (std::uint64_t a = b; a < e; ++a) {
        const double v = double(img[tv.voxel[a]]);
        ++k;
        const double d = v - mu;
        mu += d / double(k);
        m2 += d * (v - mu);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      f.mean[t] = mu;
      f.variance[t] = n > 1 ? std::max(0.0, m2 / double(n)) : 0.0;
      f.min[t] = lo;
      f.max[t] = hi;
    }
    f.small[t] = n < small_voxels;
    num_small += f.small[t];
  }
  f.num_small = num_small;
  f.num_empty = num_empty;
  return f;
}

}  // namespace vseg
