// 3-D SUSAN corner detector (definitions and the skipping rule in susan3d.hpp).
#include "volume/susan3d.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "volume/gradient.hpp"

namespace vseg {

namespace {

constexpr int LUT_N = 2048;
constexpr float LUT_UMAX = 2.f;

struct SimilarityTable {
  std::array<float, LUT_N + 2> c{};
  SimilarityTable() {
    for (int q = 0; q <= LUT_N + 1; ++q) {
      const double u = double(q) * LUT_UMAX / LUT_N;
      c[std::size_t(q)] = q > LUT_N ? 0.f : float(std::exp(-std::pow(u, 6)));
    }
    c[LUT_N] = 0.f;  // |u| >= 2: exp(-64) taken as 0
  }
  // c for |u| = |I - I0| / t, given as a = |u| * LUT_N / LUT_UMAX.
  float operator()(float a) const {
    if (!(a < float(LUT_N))) return 0.f;
    const int q = int(a);
    const float f = a - float(q);
    return c[std::size_t(q)] + f * (c[std::size_t(q) + 1] - c[std::size_t(q)]);
  }
};

// Separable min and max filters over the box [-R_a, R_a] per axis, replicated borders.
void box_min_max(const Volume<float>& in, const int R[3], std::vector<float>& mn, std::vector<float>& mx) {
  const std::int64_t nx = in.nx(), ny = in.ny(), nz = in.nz();
  const std::size_t nv = in.num_voxels();
  mn.assign(in.data.begin(), in.data.end());
  mx.assign(in.data.begin(), in.data.end());
  std::vector<float> tmn(nv), tmx(nv);
  auto pass = [&](std::int64_t n, std::int64_t stride, std::int64_t rowlen, std::int64_t groups, std::int64_t gstride,
                  int r) {
    if (r == 0) return;
    // rows of rowlen contiguous floats; n rows along the axis; out row = min/max of rows r-+R
#pragma omp parallel for schedule(static)
    for (std::int64_t q = 0; q < groups * n; ++q) {
      const std::int64_t g = q / n, a = q % n;
      const std::int64_t base = g * gstride;
      float* omn = tmn.data() + base + a * stride;
      float* omx = tmx.data() + base + a * stride;
      const float* c0 = mn.data() + base + a * stride;
      const float* c1 = mx.data() + base + a * stride;
      std::copy(c0, c0 + rowlen, omn);
      std::copy(c1, c1 + rowlen, omx);
      for (int t = -r; t <= r; ++t) {
        if (t == 0) continue;
        const std::int64_t b = std::clamp<std::int64_t>(a + t, 0, n - 1);
        const float* pmn = mn.data() + base + b * stride;
        const float* pmx = mx.data() + base + b * stride;
        for (std::int64_t i = 0; i < rowlen; ++i) {
          omn[i] = std::min(omn[i], pmn[i]);
          omx[i] = std::max(omx[i], pmx[i]);
        }
      }
    }
    std::swap(mn, tmn);
    std::swap(mx, tmx);
  };
  // x: treat each voxel as a "row" of length 1 inside lines of nx
  if (R[0] > 0) {
#pragma omp parallel for schedule(static)
    for (std::int64_t l = 0; l < ny * nz; ++l) {
      const float* s0 = mn.data() + l * nx;
      const float* s1 = mx.data() + l * nx;
      float* o0 = tmn.data() + l * nx;
      float* o1 = tmx.data() + l * nx;
      for (std::int64_t i = 0; i < nx; ++i) {
        float a = s0[i], b = s1[i];
        const std::int64_t lo = std::max<std::int64_t>(0, i - R[0]), hi = std::min<std::int64_t>(nx - 1, i + R[0]);
        for (std::int64_t m = lo; m <= hi; ++m) {
          a = std::min(a, s0[m]);
          b = std::max(b, s1[m]);
        }
        o0[i] = a;
        o1[i] = b;
      }
    }
    std::swap(mn, tmn);
    std::swap(mx, tmx);
  }
  pass(ny, nx, nx, nz, nx * ny, R[1]);
  pass(nz, nx * ny, nx * ny, 1, 0, R[2]);
}

// Eigenvalues of a symmetric 3x3 matrix (a00 a11 a22 a01 a02 a12), ascending, by the
// trigonometric closed form.
std::array<double, 3> sym3_eigenvalues(double a00, double a11, double a22, double a01, double a02, double a12) {
  const double p1 = a01 * a01 + a02 * a02 + a12 * a12;
  const double q = (a00 + a11 + a22) / 3;
  if (p1 <= 1e-30 * (q * q + 1e-300)) {
    std::array<double, 3> e{a00, a11, a22};
    std::sort(e.begin(), e.end());
    return e;
  }
  const double p2 = (a00 - q) * (a00 - q) + (a11 - q) * (a11 - q) + (a22 - q) * (a22 - q) + 2 * p1;
  const double p = std::sqrt(p2 / 6);
  const double b00 = (a00 - q) / p, b11 = (a11 - q) / p, b22 = (a22 - q) / p, b01 = a01 / p, b02 = a02 / p,
               b12 = a12 / p;
  const double r = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02));
  const double phi = r <= -1 ? M_PI / 3 : (r >= 1 ? 0 : std::acos(r) / 3);
  const double e1 = q + 2 * p * std::cos(phi);
  const double e3 = q + 2 * p * std::cos(phi + 2 * M_PI / 3);
  const double e2 = 3 * q - e1 - e3;
  return {e3, e2, e1};
}

}  // namespace

SusanResult susan_3d(const Volume<float>& in, const SusanParams& p) {
  if (!(p.radius_mm > 0) || !(p.t > 0) || !(p.g_fraction > 0 && p.g_fraction <= 1) || !(p.nms_radius_mm >= 0))
    throw Error("susan_3d: need radius > 0, t > 0, 0 < g_fraction <= 1, got r " + std::to_string(p.radius_mm) +
                ", t " + std::to_string(p.t) + ", g " + std::to_string(p.g_fraction));
  if (in.num_voxels() >= (std::size_t(1) << 32)) throw Error("susan_3d: volume exceeds 32-bit indices");
  const std::int64_t nx = in.nx(), ny = in.ny(), nz = in.nz();
  SusanResult res;
  res.response = Volume<float>(in.grid(), 0.f);
  if (in.data.empty()) return res;

  // Mask offsets with |v|_mm <= r.
  int R[3];
  for (int a = 0; a < 3; ++a) R[a] = int(std::floor(p.radius_mm / in.spacing[a] + 1e-9));
  std::vector<std::array<int, 3>> off;
  for (int c = -R[2]; c <= R[2]; ++c)
    for (int b = -R[1]; b <= R[1]; ++b)
      for (int a = -R[0]; a <= R[0]; ++a) {
        const double d2 = std::pow(a * in.spacing.x, 2) + std::pow(b * in.spacing.y, 2) + std::pow(c * in.spacing.z, 2);
        if (d2 <= p.radius_mm * p.radius_mm * (1 + 1e-12)) off.push_back({a, b, c});
      }
  std::vector<std::int64_t> lin(off.size());
  for (std::size_t m = 0; m < off.size(); ++m) lin[m] = off[m][0] + nx * (off[m][1] + ny * off[m][2]);
  res.mask_size = std::uint32_t(off.size());
  const float g = float(p.g_fraction * double(off.size()));
  const double a_star = std::pow(-std::log(p.g_fraction), 1.0 / 6.0);
  const float skip_range = float(a_star * p.t) * (1 - 1e-5f);

  std::vector<float> mn, mx;
  box_min_max(in, R, mn, mx);
  static const SimilarityTable table;
  const float scale = float(LUT_N / LUT_UMAX / p.t);
  const float* d = in.data.data();
  float* resp = res.response.data.data();

#pragma omp parallel for schedule(dynamic, 8)
  for (std::int64_t q = 0; q < ny * nz; ++q) {
    const std::int64_t j = q % ny, k = q / ny;
    const bool inner_jk = j >= R[1] && j + R[1] < ny && k >= R[2] && k + R[2] < nz;
    for (std::int64_t i = 0; i < nx; ++i) {
      const std::size_t n0 = std::size_t(i + nx * q);
      if (!(mx[n0] - mn[n0] > skip_range)) continue;  // response exactly 0 (see header)
      const float I0 = d[n0];
      float n = 0;
      if (inner_jk && i >= R[0] && i + R[0] < nx) {
        const float* c = d + n0;
        for (std::size_t m = 0; m < lin.size(); ++m) n += table(std::abs(c[lin[m]] - I0) * scale);
      } else {
        for (const auto& o : off) {
          const std::int64_t ii = std::clamp<std::int64_t>(i + o[0], 0, nx - 1);
          const std::int64_t jj = std::clamp<std::int64_t>(j + o[1], 0, ny - 1);
          const std::int64_t kk = std::clamp<std::int64_t>(k + o[2], 0, nz - 1);
          n += table(std::abs(d[ii + nx * (jj + ny * kk)] - I0) * scale);
        }
      }
      if (n < g) resp[n0] = g - n;
    }
  }

  // USAN shape test on the voxels with a response: the c-weighted covariance of the mask
  // offsets (mm) of a corner's USAN (about an octant) is nearly isotropic, that of an edge
  // or of a thin partial-volume line along an edge is elongated. Keep the response only where
  // lambda_min / lambda_max >= min_compactness.
  if (p.min_compactness > 0) {
    std::vector<std::uint32_t> pos;
    for (std::size_t n = 0; n < in.num_voxels(); ++n)
      if (resp[n] > 0) pos.push_back(std::uint32_t(n));
    std::vector<std::uint8_t> drop(pos.size(), 0);
#pragma omp parallel for schedule(dynamic, 16)
    for (std::int64_t c = 0; c < std::int64_t(pos.size()); ++c) {
      const std::uint32_t n0 = pos[std::size_t(c)];
      const std::int64_t i = n0 % nx, j = (n0 / nx) % ny, k = n0 / (nx * ny);
      const float I0 = d[n0];
      double m0 = 0, m1[3] = {0, 0, 0}, m2[6] = {0, 0, 0, 0, 0, 0};
      for (const auto& o : off) {
        const std::int64_t ii = std::clamp<std::int64_t>(i + o[0], 0, nx - 1);
        const std::int64_t jj = std::clamp<std::int64_t>(j + o[1], 0, ny - 1);
        const std::int64_t kk = std::clamp<std::int64_t>(k + o[2], 0, nz - 1);
        const double w = table(std::abs(d[ii + nx * (jj + ny * kk)] - I0) * scale);
        if (w == 0) continue;
        const double x = o[0] * in.spacing.x, y = o[1] * in.spacing.y, z = o[2] * in.spacing.z;
        m0 += w;
        m1[0] += w * x; m1[1] += w * y; m1[2] += w * z;
        m2[0] += w * x * x; m2[1] += w * y * y; m2[2] += w * z * z;
        m2[3] += w * x * y; m2[4] += w * x * z; m2[5] += w * y * z;
      }
      const double mx0 = m1[0] / m0, my0 = m1[1] / m0, mz0 = m1[2] / m0;
      const std::array<double, 3> ev = sym3_eigenvalues(m2[0] / m0 - mx0 * mx0, m2[1] / m0 - my0 * my0,
                                                        m2[2] / m0 - mz0 * mz0, m2[3] / m0 - mx0 * my0,
                                                        m2[4] / m0 - mx0 * mz0, m2[5] / m0 - my0 * mz0);
      if (!(ev[0] >= p.min_compactness * ev[2])) drop[std::size_t(c)] = 1;
    }
    for (std::size_t c = 0; c < pos.size(); ++c)
      if (drop[c]) resp[pos[c]] = 0;
  }

  // Non-maximum suppression within the NMS radius, then the weighted centroid.
  const double rn = p.nms_radius_mm > 0 ? p.nms_radius_mm : p.radius_mm;
  int Rn[3];
  for (int a = 0; a < 3; ++a) Rn[a] = int(std::floor(rn / in.spacing[a] + 1e-9));
  std::vector<std::uint32_t> cand;
  float best = 0;
  for (std::size_t n = 0; n < in.num_voxels(); ++n)
    if (resp[n] > 0) {
      cand.push_back(std::uint32_t(n));
      best = std::max(best, resp[n]);
    }
  const float floor_resp = float(p.min_response_fraction) * best;
  std::vector<std::uint8_t> keep(cand.size(), 0);
  std::vector<Vec3> cen(cand.size());
#pragma omp parallel for schedule(dynamic, 16)
  for (std::int64_t c = 0; c < std::int64_t(cand.size()); ++c) {
    const std::uint32_t n0 = cand[std::size_t(c)];
    const float r0 = resp[n0];
    if (r0 < floor_resp) continue;
    const std::int64_t i = n0 % nx, j = (n0 / nx) % ny, k = n0 / (nx * ny);
    bool is_max = true;
    double wsum = 0;
    Vec3 acc{0, 0, 0};
    for (std::int64_t dk = -Rn[2]; dk <= Rn[2] && is_max; ++dk)
      for (std::int64_t dj = -Rn[1]; dj <= Rn[1] && is_max; ++dj)
        for (std::int64_t di = -Rn[0]; di <= Rn[0]; ++di) {
          const std::int64_t ii = i + di, jj = j + dj, kk = k + dk;
          if (ii < 0 || jj < 0 || kk < 0 || ii >= nx || jj >= ny || kk >= nz) continue;
          if (std::pow(di * in.spacing.x, 2) + std::pow(dj * in.spacing.y, 2) + std::pow(dk * in.spacing.z, 2) >
              rn * rn * (1 + 1e-12))
            continue;
          const std::size_t m = std::size_t(ii + nx * (jj + ny * kk));
          const float rm = resp[m];
          if (rm > r0 || (rm == r0 && m < n0)) {
            is_max = false;
            break;
          }
          if (rm > 0) {
            wsum += rm;
            acc += double(rm) * Vec3{double(ii), double(jj), double(kk)};
          }
        }
    if (is_max) {
      keep[std::size_t(c)] = 1;
      cen[std::size_t(c)] = acc / wsum;
    }
  }
  // Sub-voxel position: the point closest, in the least-squares sense, to the tangent planes
  // of all voxels q within the mask around the corner (Foerstner's corner locator):
  //   x* = argmin_x sum_q |g_q|^2 (u_q . (x - q))^2,  i.e.  (sum g g^T) x = sum g g^T q,
  // g_q the central-difference gradient; where the three faces meet this is their common
  // point. Falls back to the response-weighted centroid when sum g g^T is near-singular
  // (lambda_min < 1e-3 lambda_max).
  const Mat3 A = in.index_to_world_matrix();
  for (std::size_t c = 0; c < cand.size(); ++c) {
    if (!keep[c]) continue;
    const std::uint32_t n0 = cand[c];
    const std::int64_t i = n0 % nx, j = (n0 / nx) % ny, k = n0 / (nx * ny);
    double S[6] = {0, 0, 0, 0, 0, 0}, b[3] = {0, 0, 0};
    for (const auto& o : off) {
      const std::int64_t ii = i + o[0], jj = j + o[1], kk = k + o[2];
      if (ii < 0 || jj < 0 || kk < 0 || ii >= nx || jj >= ny || kk >= nz) continue;
      const Vec3 gq = gradient_at(in, ii, jj, kk);
      const Vec3 q{double(ii) * in.spacing.x, double(jj) * in.spacing.y, double(kk) * in.spacing.z};
      const double gx = gq.x, gy = gq.y, gz = gq.z;
      S[0] += gx * gx; S[1] += gy * gy; S[2] += gz * gz; S[3] += gx * gy; S[4] += gx * gz; S[5] += gy * gz;
      const double gdq = gx * q.x + gy * q.y + gz * q.z;
      b[0] += gx * gdq; b[1] += gy * gdq; b[2] += gz * gdq;
    }
    Vec3 pos_mm{cen[c].x * in.spacing.x, cen[c].y * in.spacing.y, cen[c].z * in.spacing.z};
    const std::array<double, 3> ev = sym3_eigenvalues(S[0], S[1], S[2], S[3], S[4], S[5]);
    if (ev[2] > 0 && ev[0] >= 1e-3 * ev[2]) {
      Mat3 M;
      M.m = {S[0], S[3], S[4], S[3], S[1], S[5], S[4], S[5], S[2]};
      const Vec3 x = inverse(M) * Vec3{b[0], b[1], b[2]};
      // Accept only a point within the mask radius of the detected voxel.
      const Vec3 p0{double(i) * in.spacing.x, double(j) * in.spacing.y, double(k) * in.spacing.z};
      if (norm(x - p0) <= p.radius_mm) pos_mm = x;
    }
    // Kept inside the image box (the domain the mesher tessellates): near the border the
    // tangent planes may meet beyond it.
    const Vec3 idx{std::clamp(pos_mm.x / in.spacing.x, 0.0, double(nx - 1)),
                   std::clamp(pos_mm.y / in.spacing.y, 0.0, double(ny - 1)),
                   std::clamp(pos_mm.z / in.spacing.z, 0.0, double(nz - 1))};
    res.voxel.push_back(n0);
    res.corners.push_back(A * idx + in.origin);
    res.strength.push_back(resp[n0]);
  }
  return res;
}

}  // namespace vseg
