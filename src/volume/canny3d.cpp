// 3-D Canny edge detector (stages and formulas in canny3d.hpp).
#include "volume/canny3d.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "volume/gaussian.hpp"
#include "volume/gradient.hpp"

namespace vseg {

double trilinear_clamped(const Volume<float>& v, double x, double y, double z) {
  const std::int64_t nx = v.nx(), ny = v.ny(), nz = v.nz();
  x = std::clamp(x, 0.0, double(nx - 1));
  y = std::clamp(y, 0.0, double(ny - 1));
  z = std::clamp(z, 0.0, double(nz - 1));
  const std::int64_t i0 = std::min<std::int64_t>(std::int64_t(x), nx - 1);
  const std::int64_t j0 = std::min<std::int64_t>(std::int64_t(y), ny - 1);
  const std::int64_t k0 = std::min<std::int64_t>(std::int64_t(z), nz - 1);
  const std::int64_t i1 = std::min(i0 + 1, nx - 1), j1 = std::min(j0 + 1, ny - 1), k1 = std::min(k0 + 1, nz - 1);
  const double fx = x - double(i0), fy = y - double(j0), fz = z - double(k0);
  auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return double(v.data[v.index(i, j, k)]); };
  const double c00 = at(i0, j0, k0) * (1 - fx) + at(i1, j0, k0) * fx;
  const double c10 = at(i0, j1, k0) * (1 - fx) + at(i1, j1, k0) * fx;
  const double c01 = at(i0, j0, k1) * (1 - fx) + at(i1, j0, k1) * fx;
  const double c11 = at(i0, j1, k1) * (1 - fx) + at(i1, j1, k1) * fx;
  const double c0 = c00 * (1 - fy) + c10 * fy;
  const double c1 = c01 * (1 - fy) + c11 * fy;
  return c0 * (1 - fz) + c1 * fz;
}

namespace {

// The detector's sampling (trilinear_clamped), in float.
inline float trilinear(const Volume<float>& v, double x, double y, double z) { return float(trilinear_clamped(v, x, y, z)); }

struct NmsSample {
  Vec3 u;            // unit gradient direction, grid axes
  Vec3 step_index;   // h u converted to index units
  float m0, mminus, mplus;
};

inline NmsSample nms_sample(const Volume<float>& S, const Volume<float>& M, std::int64_t i, std::int64_t j,
                            std::int64_t k, double h) {
  NmsSample r;
  const Vec3 g = gradient_at(S, i, j, k);
  r.m0 = M.data[M.index(i, j, k)];
  const double gn = norm(g);
  r.u = gn > 0 ? g / gn : Vec3{0, 0, 0};
  r.step_index = {h * r.u.x / S.spacing.x, h * r.u.y / S.spacing.y, h * r.u.z / S.spacing.z};
  r.mminus = trilinear(M, double(i) - r.step_index.x, double(j) - r.step_index.y, double(k) - r.step_index.z);
  r.mplus = trilinear(M, double(i) + r.step_index.x, double(j) + r.step_index.y, double(k) + r.step_index.z);
  return r;
}

}  // namespace

double unit_gradient_divergence(const Volume<float>& S, std::int64_t i, std::int64_t j, std::int64_t k) {
  const std::int64_t nx = S.nx(), ny = S.ny(), nz = S.nz();
  if (i < 1 || j < 1 || k < 1 || i + 1 >= nx || j + 1 >= ny || k + 1 >= nz) return 0;
  const Vec3 g = gradient_at(S, i, j, k);
  const double gn = norm(g);
  if (!(gn > 0)) return 0;
  const Vec3 u = g / gn;
  const std::int64_t st[3] = {1, nx, nx * ny};
  const double sp[3] = {S.spacing.x, S.spacing.y, S.spacing.z};
  const float* c = S.data.data() + S.index(i, j, k);
  double H[3][3];
  for (int a = 0; a < 3; ++a) {
    H[a][a] = (double(c[st[a]]) - 2.0 * double(c[0]) + double(c[-st[a]])) / (sp[a] * sp[a]);
    for (int b = a + 1; b < 3; ++b) {
      const double d = double(c[st[a] + st[b]]) - double(c[st[a] - st[b]]) - double(c[-st[a] + st[b]]) +
                       double(c[-st[a] - st[b]]);
      H[a][b] = H[b][a] = d / (4 * sp[a] * sp[b]);
    }
  }
  double trace = 0, uhu = 0;
  for (int a = 0; a < 3; ++a) {
    trace += H[a][a];
    for (int b = 0; b < 3; ++b) uhu += u[a] * H[a][b] * u[b];
  }
  return (trace - uhu) / gn;
}

CannyResult canny_3d(const Volume<float>& in, const CannyParams& p) {
  if (!(p.sigma_mm >= 0) || !(p.low >= 0) || !(p.high >= p.low) || !std::isfinite(p.high))
    throw Error("canny_3d: need sigma >= 0 and 0 <= low <= high, got sigma " + std::to_string(p.sigma_mm) +
                ", low " + std::to_string(p.low) + ", high " + std::to_string(p.high));
  if (in.num_voxels() >= (std::size_t(1) << 32))
    throw Error("canny_3d: volume of " + std::to_string(in.num_voxels()) + " voxels exceeds 32-bit indices");
  CannyResult res;
  res.edges = Volume<std::uint8_t>(in.grid(), 0);
  if (in.data.empty()) return res;
  const std::int64_t nx = in.nx(), ny = in.ny(), nz = in.nz();
  const Volume<float> S = p.sigma_mm > 0 ? gaussian_filter(in, {p.sigma_mm, p.sigma_mm, p.sigma_mm}) : in;
  const Volume<float> M = gradient_magnitude(S);
  const double h = std::min({in.spacing.x, in.spacing.y, in.spacing.z});
  const float low = float(p.low), high = float(p.high);

  // Stage 3: non-maximum suppression; mark 1 = survivor >= low, 2 = survivor >= high.
  std::uint8_t* mark = res.edges.data.data();
#pragma omp parallel for schedule(dynamic, 4)
  for (std::int64_t q = 0; q < ny * nz; ++q) {
    const std::int64_t j = q % ny, k = q / ny;
    for (std::int64_t i = 0; i < nx; ++i) {
      const std::size_t n = std::size_t(i + nx * q);
      const float m0 = M.data[n];
      if (!(m0 >= low) || m0 == 0) continue;
      const NmsSample s = nms_sample(S, M, i, j, k, h);
      if (m0 > s.mminus && m0 >= s.mplus) mark[n] = m0 >= high ? 2 : 1;
    }
  }

  // Stage 4: hysteresis, 26-connected flood fill from the strong survivors (mark 2 -> 3).
  std::vector<std::uint32_t> stack;
  const std::size_t nv = in.num_voxels();
  for (std::size_t n = 0; n < nv; ++n) {
    if (mark[n] != 2) continue;
    mark[n] = 3;
    stack.push_back(std::uint32_t(n));
    while (!stack.empty()) {
      const std::uint32_t c = stack.back();
      stack.pop_back();
      const std::int64_t ci = c % nx, cj = (c / nx) % ny, ck = c / (nx * ny);
      for (std::int64_t dk = -1; dk <= 1; ++dk) {
        const std::int64_t kk = ck + dk;
        if (kk < 0 || kk >= nz) continue;
        for (std::int64_t dj = -1; dj <= 1; ++dj) {
          const std::int64_t jj = cj + dj;
          if (jj < 0 || jj >= ny) continue;
          for (std::int64_t di = -1; di <= 1; ++di) {
            const std::int64_t ii = ci + di;
            if (ii < 0 || ii >= nx) continue;
            const std::size_t m = std::size_t(ii + nx * (jj + ny * kk));
            if (mark[m] == 1 || mark[m] == 2) {
              mark[m] = 3;
              stack.push_back(std::uint32_t(m));
            }
          }
        }
      }
    }
  }
  for (std::size_t n = 0; n < nv; ++n) {
    if (mark[n] == 3) res.voxel.push_back(std::uint32_t(n));
    mark[n] = mark[n] == 3 ? 1 : 0;
  }

  // Stage 5: sub-voxel positions, directions and magnitudes of the edge voxels.
  const std::size_t ne = res.voxel.size();
  res.position.resize(ne);
  res.normal.resize(ne);
  res.magnitude.resize(ne);
  const Mat3 A = in.index_to_world_matrix();
#pragma omp parallel for schedule(static)
  for (std::int64_t e = 0; e < std::int64_t(ne); ++e) {
    const std::uint32_t n = res.voxel[std::size_t(e)];
    const std::int64_t i = n % nx, j = (n / nx) % ny, k = n / (nx * ny);
    const NmsSample s = nms_sample(S, M, i, j, k, h);
    const double den = double(s.mminus) - 2.0 * double(s.m0) + double(s.mplus);
    double t = den < 0 ? 0.5 * (double(s.mminus) - double(s.mplus)) / den : 0.0;  // in units of h
    t = std::clamp(t, -0.5, 0.5);
    // Two refinements: the parabola through M at x - h u, x, x + h u re-centred on the
    // estimate x (the first fit, centred on the voxel, is biased by the asymmetric
    // interpolation of M around a peak off the voxel centre).
    for (int it = 0; it < 2; ++it) {
      const double cx = double(i) + t * s.step_index.x, cy = double(j) + t * s.step_index.y,
                   cz = double(k) + t * s.step_index.z;
      const double m0 = trilinear(M, cx, cy, cz);
      const double mm = trilinear(M, cx - s.step_index.x, cy - s.step_index.y, cz - s.step_index.z);
      const double mp = trilinear(M, cx + s.step_index.x, cy + s.step_index.y, cz + s.step_index.z);
      const double d2 = mm - 2 * m0 + mp;
      if (!(d2 < 0)) break;
      t = std::clamp(t + 0.5 * (mm - mp) / d2, -0.5, 0.5);
    }
    // Stage 6: the curvature correction (header): c = (sigma^2 / 2) div u along u, in units
    // of h like t, at most half a voxel.
    if (p.curvature_correction && p.sigma_mm > 0) {
      const double div = unit_gradient_divergence(S, i, j, k);
      t += std::clamp(0.5 * p.sigma_mm * p.sigma_mm * div / h, -0.5, 0.5);
    }
    // Kept inside the image box (the domain the mesher tessellates): at a border voxel the
    // parabola's vertex may fall beyond the last voxel centre.
    const Vec3 idx{std::clamp(double(i) + t * s.step_index.x, 0.0, double(nx - 1)),
                   std::clamp(double(j) + t * s.step_index.y, 0.0, double(ny - 1)),
                   std::clamp(double(k) + t * s.step_index.z, 0.0, double(nz - 1))};
    res.position.set(std::size_t(e), A * idx + in.origin);
    res.normal.set(std::size_t(e), normalized(in.direction * s.u));
    res.magnitude[std::size_t(e)] = s.m0;
  }
  return res;
}

}  // namespace vseg
