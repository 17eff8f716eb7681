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

namespace vseg {

TetTexture tet_texture(const TetFeatures& f, const TetVoxels& tv, const Volume<float>& image,
                       const std::int32_t* adj, const TextureOptions& o) {
  const Grid& g = image.grid();
  const std::size_t T = f.num_tets();
  if (tv.num_tets() != T || tv.dims != g.dims) throw Error("tet texture: features, voxels and image disagree");
  if (o.ring && !adj) throw Error("tet texture: ring features need the face adjacency");
  if (o.glcm && (o.levels < 2 || o.levels > 256)) throw Error("tet texture: levels must be in 2..256");
  TetTexture r;
  if (o.ring) r.names.insert(r.names.end(), {"ring_mean", "ring_std"});
  if (o.glcm) r.names.insert(r.names.end(), {"glcm_contrast", "glcm_homogeneity"});
  if (o.lbp)
    for (int b = 0; b <= 6; ++b) r.names.push_back("lbp_" + std::to_string(b));
  r.d = int(r.names.size());
  r.x.assign(T * std::size_t(r.d), 0);
  if (r.d == 0) return r;
  double lo = o.lo, hi = o.hi;
  if (o.glcm && !(lo < hi)) {
    std::vector<float> v(image.data.begin(), image.data.end());
    const std::size_t a = v.size() / 100, b = v.size() - 1 - v.size() / 100;
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(a), v.end());
    lo = v[a];
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(b), v.end());
    hi = v[b];
    if (!(lo < hi)) hi = lo + 1;
  }
  const float* img = image.data.data();
  const std::int64_t nx = g.nx(), ny = g.ny(), nz = g.nz();
  const std::size_t L = std::size_t(o.levels);
  auto level = [&](float v) {
    const double q = (double(v) - lo) / (hi - lo) * double(L);
    return std::size_t(std::clamp(q, 0.0, double(L) - 1.0));
  };
#pragma omp parallel
  {
    std::vector<double> glcm(o.glcm ? L * L : 0);
#pragma omp for schedule(dynamic, 256)
    for (std::size_t t = 0; t < T; ++t) {
      double* out = &r.x[t * std::size_t(r.d)];
      int col = 0;
      if (o.ring) {
        double n = f.count[t], mean = f.mean[t], m2 = f.variance[t] * f.count[t];
        for (int i = 0; i < 4; ++i) {
          const std::int32_t u = adj[4 * t + std::size_t(i)];
          if (u < 0 || f.count[std::size_t(u)] == 0) continue;
          const double nb = f.count[std::size_t(u)], d = f.mean[std::size_t(u)] - mean, tot = n + nb;
          m2 += f.variance[std::size_t(u)] * nb + d * d * n * nb / tot;
          mean += d * nb / tot;
          n = tot;
        }
        out[col++] = mean;
        out[col++] = n > 0 ? std::sqrt(std::max(0.0, m2 / n)) : 0;
      }
      const std::uint64_t b = tv.begin[t], e = tv.begin[t + 1];
      if (o.glcm) {
        std::fill(glcm.begin(), glcm.end(), 0.0);
        double pairs = 0;
        // The tet's voxels are ascending linear indices: v + 1, v + nx, v + nx ny are found by
        // binary search in its own list.
        const std::uint32_t* vb = tv.voxel.data() + b;
        const std::uint32_t* ve = tv.voxel.data() + e;
        for (const std::uint32_t* p = vb; p != ve; ++p) {
          const std::uint32_t v = *p;
          const std::int64_t i = std::int64_t(v % std::uint64_t(nx));
          const std::int64_t j = std::int64_t((v / std::uint64_t(nx)) % std::uint64_t(ny));
          const std::int64_t k = std::int64_t(v / std::uint64_t(nx * ny));
          const std::size_t lv = level(img[v]);
          const std::int64_t steps[3] = {i + 1 < nx ? 1 : 0, j + 1 < ny ? nx : 0, k + 1 < nz ? nx * ny : 0};
          for (std::int64_t s : steps) {
            if (s == 0) continue;
            const std::uint32_t w = std::uint32_t(std::int64_t(v) + s);
            if (!std::binary_search(p + 1, ve, w)) continue;
            const std::size_t lw = level(img[w]);
            glcm[lv * L + lw] += 1;
            glcm[lw * L + lv] += 1;
            pairs += 2;
          }
        }
        double contrast = 0, homogeneity = 0;
        if (pairs > 0) {
          for (std::size_t a = 0; a < L; ++a)
            for (std::size_t c = 0; c < L; ++c) {
              const double p = glcm[a * L + c] / pairs;
              if (p == 0) continue;
              const double dd = double(a) - double(c);
              contrast += p * dd * dd;
              homogeneity += p / (1 + std::abs(dd));
            }
        } else {
          homogeneity = 1;
        }
        out[col++] = contrast;
        out[col++] = homogeneity;
      }
      if (o.lbp) {
        double hist[7] = {0, 0, 0, 0, 0, 0, 0};
        for (std::uint64_t a = b; a < e; ++a) {
          const std::uint32_t v = tv.voxel[a];
          const std::int64_t i = std::int64_t(v % std::uint64_t(nx));
          const std::int64_t j = std::int64_t((v / std::uint64_t(nx)) % std::uint64_t(ny));
          const std::int64_t k = std::int64_t(v / std::uint64_t(nx * ny));
          const float c = img[v];
          int bits = 0;
          const std::int64_t nb[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k}, {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
          for (const auto& q : nb) {
            const std::int64_t qi = std::clamp<std::int64_t>(q[0], 0, nx - 1), qj = std::clamp<std::int64_t>(q[1], 0, ny - 1),
                               qk = std::clamp<std::int64_t>(q[2], 0, nz - 1);
            bits += img[g.index(qi, qj, qk)] >= c;
          }
          hist[bits] += 1;
        }
        const double n = double(e - b);
        for (int q = 0; q <= 6; ++q) out[col++] = n > 0 ? hist[q] / n : (q == 6 ? 1.0 : 0.0);
      }
    }
  }
  return r;
}

}  // namespace vseg
