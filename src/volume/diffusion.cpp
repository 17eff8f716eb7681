// Anisotropic diffusion: Perona-Malik (both conductance functions) and the curvature-driven
// variant; explicit time stepping, Neumann borders. Equations in diffusion.hpp.
#include "volume/diffusion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace vseg {

namespace {

struct Cond {
  bool exponential;
  float inv_k2;  // 1 / kappa^2
  // c(x) with x2 = x^2.
  float operator()(float x2) const {
    const float u = x2 * inv_k2;
    return exponential ? std::exp(-u) : 1.f / (1.f + u);
  }
};

// One Perona-Malik step: out = in + dt * sum of face fluxes.
void perona_malik_step(const Volume<float>& in, Volume<float>& out, Cond c, float dt) {
  const std::int64_t nx = in.nx(), ny = in.ny(), nz = in.nz();
  const float wx = float(1 / (in.spacing.x * in.spacing.x));
  const float wy = float(1 / (in.spacing.y * in.spacing.y));
  const float wz = float(1 / (in.spacing.z * in.spacing.z));
  const float* d = in.data.data();
  float* o = out.data.data();
#pragma omp parallel
  {
    std::vector<float> fx(std::size_t(nx) + 1);  // x-face fluxes of one row
#pragma omp for schedule(static)
    for (std::int64_t q = 0; q < ny * nz; ++q) {
      const std::int64_t j = q % ny, k = q / ny;
      const float* c0 = d + nx * q;
      const float* ym = d + nx * ((j > 0 ? j - 1 : j) + ny * k);
      const float* yp = d + nx * ((j + 1 < ny ? j + 1 : j) + ny * k);
      const float* zm = d + nx * (j + ny * (k > 0 ? k - 1 : k));
      const float* zp = d + nx * (j + ny * (k + 1 < nz ? k + 1 : k));
      // x faces of the row once each: fx[i] = flux into voxel i-1 from voxel i
      // = c(|D|/s_x) D w_x with D = I(i) - I(i-1); fx[0] = fx[nx] = 0 (Neumann).
      fx[0] = 0;
      fx[std::size_t(nx)] = 0;
      for (std::int64_t i = 1; i < nx; ++i) {
        const float D = c0[i] - c0[i - 1];
        fx[std::size_t(i)] = c(D * D * wx) * D * wx;
      }
      float* orow = o + nx * q;
      for (std::int64_t i = 0; i < nx; ++i) {
        const float v = c0[i];
        const float a = ym[i] - v, b = yp[i] - v, e = zm[i] - v, f = zp[i] - v;
        float s = fx[std::size_t(i) + 1] - fx[std::size_t(i)];
        s += c(a * a * wy) * a * wy;
        s += c(b * b * wy) * b * wy;
        s += c(e * e * wz) * e * wz;
        s += c(f * f * wz) * f * wz;
        orow[i] = v + dt * s;
      }
    }
  }
}

// One curvature-driven step (modified curvature diffusion equation).
void curvature_step(const Volume<float>& in, Volume<float>& out, Cond c, float dt) {
  const std::int64_t nx = in.nx(), ny = in.ny(), nz = in.nz();
  const float s[3] = {float(in.spacing.x), float(in.spacing.y), float(in.spacing.z)};
  const float* d = in.data.data();
  float* o = out.data.data();
  const float eps = 1e-12f;
#pragma omp parallel for schedule(static)
  for (std::int64_t q = 0; q < ny * nz; ++q) {
    const std::int64_t j = q % ny, k = q / ny;
    for (std::int64_t i = 0; i < nx; ++i) {
      // 3x3x3 neighbourhood with replicated borders: n[a][b][c], offsets -1..1.
      float n[3][3][3];
      for (int dk = -1; dk <= 1; ++dk) {
        const std::int64_t kk = std::clamp<std::int64_t>(k + dk, 0, nz - 1);
        for (int dj = -1; dj <= 1; ++dj) {
          const std::int64_t jj = std::clamp<std::int64_t>(j + dj, 0, ny - 1);
          const float* r = d + nx * (jj + ny * kk);
          for (int di = -1; di <= 1; ++di) n[di + 1][dj + 1][dk + 1] = r[std::clamp<std::int64_t>(i + di, 0, nx - 1)];
        }
      }
      auto at = [&](int a, int b, int e) { return n[a + 1][b + 1][e + 1]; };
      // Central gradient at the voxel.
      const float gx = (at(1, 0, 0) - at(-1, 0, 0)) / (2 * s[0]);
      const float gy = (at(0, 1, 0) - at(0, -1, 0)) / (2 * s[1]);
      const float gz = (at(0, 0, 1) - at(0, 0, -1)) / (2 * s[2]);
      const float gmag = std::sqrt(gx * gx + gy * gy + gz * gz);
      float div = 0;
      for (int ax = 0; ax < 3; ++ax) {
        for (int sg = -1; sg <= 1; sg += 2) {
          // Face between the voxel and its neighbour at offset sg along axis ax.
          int off[3] = {0, 0, 0};
          off[ax] = sg;
          const float Dn = (at(off[0], off[1], off[2]) - at(0, 0, 0)) / s[ax];  // outward normal derivative
          float t2 = 0;
          for (int bx = 0; bx < 3; ++bx) {
            if (bx == ax) continue;
            int p1[3] = {0, 0, 0}, m1[3] = {0, 0, 0}, p2[3] = {off[0], off[1], off[2]}, m2[3] = {off[0], off[1], off[2]};
            p1[bx] = 1; m1[bx] = -1; p2[bx] += 1; m2[bx] -= 1;
            const float T = ((at(p1[0], p1[1], p1[2]) - at(m1[0], m1[1], m1[2])) +
                             (at(p2[0], p2[1], p2[2]) - at(m2[0], m2[1], m2[2]))) / (4 * s[bx]);
            t2 += T * T;
          }
          const float g2 = Dn * Dn + t2;
          const float gf = std::sqrt(g2);
          div += c(g2) * Dn / (gf + eps) / s[ax];
        }
      }
      o[nx * q + i] = at(0, 0, 0) + dt * gmag * div;
    }
  }
}

}  // namespace

double diffusion_max_time_step(Vec3 spacing, DiffusionScheme scheme) {
  const double pm = 1.0 / (2.0 * (1 / (spacing.x * spacing.x) + 1 / (spacing.y * spacing.y) +
                                  1 / (spacing.z * spacing.z)));
  return scheme == DiffusionScheme::perona_malik ? pm : pm * 3.0 / 8.0;
}

Volume<float> anisotropic_diffusion(const Volume<float>& in, const DiffusionParams& p) {
  if (!(p.kappa > 0) || !std::isfinite(p.kappa))
    throw Error("anisotropic_diffusion: conductance kappa must be > 0, got " + std::to_string(p.kappa));
  if (p.iterations < 0)
    throw Error("anisotropic_diffusion: iterations must be >= 0, got " + std::to_string(p.iterations));
  const double bound = diffusion_max_time_step(in.spacing, p.scheme);
  const double dt = p.time_step == 0 ? bound : p.time_step;
  if (!(dt > 0) || dt > bound * (1 + 1e-12))
    throw Error("anisotropic_diffusion: time step " + std::to_string(dt) + " mm^2 outside (0, " +
                std::to_string(bound) + "], the 3-D stability bound for spacing " + std::to_string(in.spacing.x) +
                "x" + std::to_string(in.spacing.y) + "x" + std::to_string(in.spacing.z) + " mm");
  Volume<float> cur = in;
  if (p.iterations == 0 || in.data.empty()) return cur;
  Volume<float> next(in.grid());
  const Cond c{p.conductance == Conductance::exponential, float(1 / (p.kappa * p.kappa))};
  for (int it = 0; it < p.iterations; ++it) {
    if (p.scheme == DiffusionScheme::perona_malik)
      perona_malik_step(cur, next, c, float(dt));
    else
      curvature_step(cur, next, c, float(dt));
    std::swap(cur.data, next.data);
  }
  return cur;
}

}  // namespace vseg
