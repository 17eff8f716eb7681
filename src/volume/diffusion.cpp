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

// Flux across one face: c(|D| / s) D / s^2 with D the difference across it, w = 1 / s^2.
// flux(-D) == -flux(D) exactly (IEEE negation), so a face is evaluated once and used with
// both signs by the two voxels it separates.
template <bool Exponential>
inline float face_flux(float D, float w, float inv_k2) {
  const float u = D * D * w * inv_k2;
  const float c = Exponential ? std::exp(-u) : 1.f / (1.f + u);
  return c * D * w;
}

// One Perona-Malik step: out = in + dt * sum of the six face fluxes of each voxel,
//   s = (F_x(i+1/2) - F_x(i-1/2)) + (F_y(j+1/2) - F_y(j-1/2)) + (F_z(k+1/2) - F_z(k-1/2)),
// F_a(p + e_a/2) = flux(I(p + e_a) - I(p)), zero on the border faces (Neumann), summed in
// this order for every voxel. Every face is evaluated once: the x faces of a row in a row
// buffer, the y faces between consecutive rows of a slice in a second one, the z faces
// between consecutive slices in a per-thread plane (a thread whose previous slice was k-1
// reuses them; at the first slice of its block it evaluates the k-1/2 faces itself, with the
// same operations, so the result does not depend on the number of threads). 3 conductance
// evaluations per voxel instead of 5, no copy of the input and no zero-filled ping-pong
// volume, which together cut the time of an iteration (figures:
// paper/measurements_from_code_comments.md).
template <bool Exponential>
void perona_malik_step(const Volume<float>& in, Volume<float>& out, float inv_k2, float dt) {
  const std::int64_t nx = in.nx(), ny = in.ny(), nz = in.nz(), slice = nx * ny;
  const float wx = float(1 / (in.spacing.x * in.spacing.x));
  const float wy = float(1 / (in.spacing.y * in.spacing.y));
  const float wz = float(1 / (in.spacing.z * in.spacing.z));
  const float* d = in.data.data();
  float* o = out.data.data();
#pragma omp parallel
  {
    std::vector<float> fx(std::size_t(nx) + 1);      // x faces of one row: fx[i] = F_x(i - 1/2)
    std::vector<float> fy(static_cast<std::size_t>(nx));        // y faces F_y(j - 1/2) of the current row
    std::vector<float> fz(static_cast<std::size_t>(slice));       // z faces F_z(k - 1/2) of the whole slice
    std::int64_t prev_k = -2;                        // last slice this thread processed
#pragma omp for schedule(static)
    for (std::int64_t k = 0; k < nz; ++k) {
      const bool have_fz = prev_k == k - 1;
      prev_k = k;
      for (std::int64_t j = 0; j < ny; ++j) {
        const float* c0 = d + k * slice + j * nx;
        float* zf = fz.data() + j * nx;
        // F_z(k - 1/2) of this row, unless carried over from slice k-1.
        if (k == 0) {
          std::fill(zf, zf + nx, 0.f);
        } else if (!have_fz) {
          const float* zm = c0 - slice;
          for (std::int64_t i = 0; i < nx; ++i) zf[i] = face_flux<Exponential>(c0[i] - zm[i], wz, inv_k2);
        }
        // F_y(j - 1/2): fy holds F_y(j - 1/2) from the previous row (row j-1's upper face).
        if (j == 0) std::fill(fy.begin(), fy.end(), 0.f);
        fx[0] = 0;
        fx[std::size_t(nx)] = 0;
        for (std::int64_t i = 1; i < nx; ++i) fx[std::size_t(i)] = face_flux<Exponential>(c0[i] - c0[i - 1], wx, inv_k2);
        const float* yp = c0 + nx;
        const float* zp = c0 + slice;
        const bool has_yp = j + 1 < ny, has_zp = k + 1 < nz;
        float* orow = o + k * slice + j * nx;
        for (std::int64_t i = 0; i < nx; ++i) {
          const float v = c0[i];
          const float fy_up = has_yp ? face_flux<Exponential>(yp[i] - v, wy, inv_k2) : 0.f;
          const float fz_up = has_zp ? face_flux<Exponential>(zp[i] - v, wz, inv_k2) : 0.f;
          float s = fx[std::size_t(i) + 1] - fx[std::size_t(i)];
          s += fy_up - fy[std::size_t(i)];
          s += fz_up - zf[i];
          orow[i] = v + dt * s;
          fy[std::size_t(i)] = fy_up;
          zf[i] = fz_up;
        }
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
  if (p.iterations == 0 || in.data.empty()) return in;
  const Cond c{p.conductance == Conductance::exponential, float(1 / (p.kappa * p.kappa))};
  // Ping-pong between two volumes allocated once, unwritten (each step writes every voxel,
  // first touching the pages in its own parallel loop); the first step reads `in` directly.
  Volume<float> cur(in.grid(), uninitialized), next;
  for (int it = 0; it < p.iterations; ++it) {
    const Volume<float>& src = it == 0 ? in : cur;
    Volume<float>& dst = it == 0 ? cur : next;
    if (it == 1) next = Volume<float>(in.grid(), uninitialized);
    if (p.scheme == DiffusionScheme::perona_malik) {
      if (c.exponential)
        perona_malik_step<true>(src, dst, c.inv_k2, float(dt));
      else
        perona_malik_step<false>(src, dst, c.inv_k2, float(dt));
    } else {
      curvature_step(src, dst, c, float(dt));
    }
    if (it > 0) std::swap(cur.data, next.data);
  }
  return cur;
}

}  // namespace vseg
