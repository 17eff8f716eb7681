// 3-D SUSAN corner detector (definitions and the skipping rule in susan3d.hpp).
#include "volume/susan3d.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>

#include "volume/gradient.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace vseg {

namespace {

constexpr int LUT_N = 2048;
constexpr float LUT_UMAX = 2.f;

struct SimilarityTable {
  // Per entry q: c(q) and the slope c(q + 1) - c(q) (the same float difference the
  // interpolation would take), side by side: one look-up per term.
  struct Entry {
    float c, d;
  };
  std::array<Entry, LUT_N + 2> e{};
  SimilarityTable() {
    std::array<float, LUT_N + 2> c{};
    for (int q = 0; q <= LUT_N + 1; ++q) {
      const double u = double(q) * LUT_UMAX / LUT_N;
      c[std::size_t(q)] = q > LUT_N ? 0.f : float(std::exp(-std::pow(u, 6)));
    }
    c[LUT_N] = 0.f;  // |u| >= 2: exp(-64) taken as 0
    for (int q = 0; q <= LUT_N + 1; ++q)
      e[std::size_t(q)] = {c[std::size_t(q)], q <= LUT_N ? c[std::size_t(q) + 1] - c[std::size_t(q)] : 0.f};
  }
  // c for |u| = |I - I0| / t, given as a = |u| * LUT_N / LUT_UMAX. Without a branch: a >=
  // LUT_N (or NaN) reads entry LUT_N, c = 0 and slope 0, so the result is +0 as by a test,
  // and the terms across an edge (about half of a mask there) cost no mispredicted branch.
  // The clamp is one MINSS (x86-64): g++ 12 compiled the conditional as a branch, which
  // mispredicts on the masks across an edge (CPU time of the area sums at 512 x 512 x 216:
  // tools/bench/bench_pipeline, paper/bench_pipeline_2026-12-24d.txt). MINSS(a, L) is
  // a < L ? a : L, NaN included, so the value is reference()'s bit for bit.
  float operator()(float a) const {
#if defined(__SSE__) && (defined(__x86_64__) || defined(__i386__))
    // MINSS in place: the intrinsics' _mm_set_ss took the value through a general register.
    float x = a;
    asm("minss %1, %0" : "+x"(x) : "x"(float(LUT_N)));
#else
    const float x = a < float(LUT_N) ? a : float(LUT_N);
#endif
    return at(x);
  }
  // The same with the clamp written out (the slow twin's form).
  float reference(float a) const { return at(a < float(LUT_N) ? a : float(LUT_N)); }

 private:
  float at(float x) const {
    const int q = int(x);
    const float f = x - float(q);
    const Entry& t = e[std::size_t(q)];
    return t.c + f * t.d;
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

namespace {

void check_params(const SusanParams& p) {
  if (!(p.radius_mm > 0) || !(p.t > 0) || !(p.g_fraction > 0 && p.g_fraction <= 1) || !(p.nms_radius_mm >= 0) ||
      !(p.mask_spacing_mm >= 0 && p.mask_spacing_mm <= p.radius_mm))
    throw Error("susan_3d: need radius > 0, t > 0, 0 < g_fraction <= 1, got r " + std::to_string(p.radius_mm) +
                ", t " + std::to_string(p.t) + ", g " + std::to_string(p.g_fraction) + " (and 0 <= mask spacing <= r)");
}

// The mask: offsets with |v|_mm <= r in order of increasing distance (ties: lexicographic
// in (c, b, a)), their linear offsets, the half-widths R, g and the table's scale.
struct SusanMask {
  int R[3];
  std::vector<std::array<int, 3>> off;
  std::vector<std::int64_t> lin;
  std::vector<double> mm;  // 3 per offset: the offset in mm (a * sx, b * sy, c * sz)
  std::vector<double> lanes;  // 10 per offset: (1, x), (y, z), (x, y), (z, y), (z, z) of mm (usan_compact_from_fast)
  float g = 0, scale = 0;
};

SusanMask make_mask(const Volume<float>& in, const SusanParams& p) {
  SusanMask mk;
  // Per axis, the lattice step in voxels, L_a = mask_spacing_mm / spacing_a; offset o is on
  // the lattice when it is the nearest voxel of a lattice point, o = round(k L_a) for an
  // integer k (every o where L_a <= 1).
  double L[3], R[3], box = 1;
  for (int a = 0; a < 3; ++a) {
    R[a] = std::floor(p.radius_mm / in.spacing[a] + 1e-9);
    box *= 2 * R[a] + 1;
    L[a] = p.mask_spacing_mm / in.spacing[a];
  }
  // The mask's box is enumerated: a radius of metres on millimetre voxels (vseg corners
  // --radius 1e6 did not finish) is refused, not walked.
  if (box > 1e8) {
    char msg[160];
    std::snprintf(msg, sizeof msg, "susan_3d: a mask of radius %g mm spans %.3g voxel offsets (more than 1e8)",
                  p.radius_mm, box);
    throw Error(msg);
  }
  for (int a = 0; a < 3; ++a) mk.R[a] = int(R[a]);
  auto on_lattice = [&](int o, int a) {
    if (!(L[a] > 1 + 1e-9)) return true;
    return std::lround(double(std::lround(double(o) / L[a])) * L[a]) == o;
  };
  std::vector<std::pair<double, std::array<int, 3>>> o;
  for (int c = -mk.R[2]; c <= mk.R[2]; ++c)
    for (int b = -mk.R[1]; b <= mk.R[1]; ++b)
      for (int a = -mk.R[0]; a <= mk.R[0]; ++a) {
        if (!on_lattice(a, 0) || !on_lattice(b, 1) || !on_lattice(c, 2)) continue;
        const double d2 = std::pow(a * in.spacing.x, 2) + std::pow(b * in.spacing.y, 2) + std::pow(c * in.spacing.z, 2);
        if (d2 <= p.radius_mm * p.radius_mm * (1 + 1e-12)) o.push_back({d2, {a, b, c}});
      }
  std::stable_sort(o.begin(), o.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  for (const auto& e : o) mk.off.push_back(e.second);
  mk.lin.resize(mk.off.size());
  mk.mm.resize(3 * mk.off.size());
  for (std::size_t m = 0; m < mk.off.size(); ++m) {
    mk.lin[m] = mk.off[m][0] + in.nx() * (mk.off[m][1] + in.ny() * std::int64_t(mk.off[m][2]));
    mk.mm[3 * m] = mk.off[m][0] * in.spacing.x;
    mk.mm[3 * m + 1] = mk.off[m][1] * in.spacing.y;
    mk.mm[3 * m + 2] = mk.off[m][2] * in.spacing.z;
  }
  mk.lanes.resize(10 * mk.off.size());
  for (std::size_t m = 0; m < mk.off.size(); ++m) {
    const double x = mk.mm[3 * m], y = mk.mm[3 * m + 1], z = mk.mm[3 * m + 2];
    const double l[10] = {1, x, y, z, x, y, z, y, z, z};
    std::copy(l, l + 10, mk.lanes.begin() + std::ptrdiff_t(10 * m));
  }
  mk.g = float(p.g_fraction * double(mk.off.size()));
  mk.scale = float(LUT_N / LUT_UMAX / p.t);
  return mk;
}

const SimilarityTable& similarity_table() {
  static const SimilarityTable table;
  return table;
}

// n(p0) of voxel (i, j, k), summed in mask order; stops once n >= stop (pass +inf for the
// whole sum). w (optional, N entries): receives each term c(v) summed, in mask order.
// Reference: the table's clamp written out (the slow twin); the same value bit for bit.
template <bool Reference = false>
float usan_area(const Volume<float>& in, const SusanMask& mk, std::int64_t i, std::int64_t j, std::int64_t k,
                float stop, float* w = nullptr) {
  const std::int64_t nx = in.nx(), ny = in.ny(), nz = in.nz();
  const SimilarityTable& table = similarity_table();
  auto sim = [&table](float a) { return Reference ? table.reference(a) : table(a); };
  const float* d = in.data.data();
  const std::size_t n0 = std::size_t(i + nx * (j + ny * k));
  const float I0 = d[n0];
  const std::size_t M = mk.off.size();
  // Locals: the stores into w would otherwise make the compiler reload them every term.
  const std::int64_t* lin = mk.lin.data();
  const float scale = mk.scale;
  constexpr std::size_t kChunk = 32;  // terms between two checks of the early stop
  float n = 0;
  if (i >= mk.R[0] && i + mk.R[0] < nx && j >= mk.R[1] && j + mk.R[1] < ny && k >= mk.R[2] && k + mk.R[2] < nz) {
    const float* c = d + n0;
    for (std::size_t m = 0; m < M;) {
      const std::size_t end = std::min(M, m + kChunk);
      if (w) {
        for (; m < end; ++m) n += (w[m] = sim(std::abs(c[lin[m]] - I0) * scale));
      } else {
        for (; m < end; ++m) n += sim(std::abs(c[lin[m]] - I0) * scale);
      }
      if (n >= stop) break;
    }
  } else {
    for (std::size_t m = 0; m < M;) {
      const std::size_t end = std::min(M, m + kChunk);
      for (; m < end; ++m) {
        const auto& o = mk.off[m];
        const std::int64_t ii = std::clamp<std::int64_t>(i + o[0], 0, nx - 1);
        const std::int64_t jj = std::clamp<std::int64_t>(j + o[1], 0, ny - 1);
        const std::int64_t kk = std::clamp<std::int64_t>(k + o[2], 0, nz - 1);
        const float c = sim(std::abs(d[ii + nx * (jj + ny * kk)] - I0) * scale);
        if (w) w[m] = c;
        n += c;
      }
      if (n >= stop) break;
    }
  }
  return n;
}

// The USAN shape test from the N weights c(v) of a voxel's mask, in mask order:
// lambda_min / lambda_max of their offsets' (mm) covariance >= min_compactness.
bool usan_compact_from(const SusanMask& mk, const float* wts, double min_compactness) {
  double m0 = 0, m1[3] = {0, 0, 0}, m2[6] = {0, 0, 0, 0, 0, 0};
  for (std::size_t m = 0; m < mk.off.size(); ++m) {
    const double w = wts[m];
    if (w == 0) continue;
    const double x = mk.mm[3 * m], y = mk.mm[3 * m + 1], z = mk.mm[3 * m + 2];
    m0 += w;
    m1[0] += w * x; m1[1] += w * y; m1[2] += w * z;
    m2[0] += w * x * x; m2[1] += w * y * y; m2[2] += w * z * z;
    m2[3] += w * x * y; m2[4] += w * x * z; m2[5] += w * y * z;
  }
  const double mx0 = m1[0] / m0, my0 = m1[1] / m0, mz0 = m1[2] / m0;
  const std::array<double, 3> ev = sym3_eigenvalues(m2[0] / m0 - mx0 * mx0, m2[1] / m0 - my0 * my0,
                                                    m2[2] / m0 - mz0 * mz0, m2[3] / m0 - mx0 * my0,
                                                    m2[4] / m0 - mx0 * mz0, m2[5] / m0 - my0 * mz0);
  return ev[0] >= min_compactness * ev[2];
}

// usan_compact_from with the ten sums in five pairs of SSE2 lanes: each lane does the scalar
// form's multiplications and additions in the same order ((w x) y, added in mask order), so
// the moments and the answer are the same bit for bit. The scalar form skips w = 0; here
// those terms add +-0, which leaves every sum as it is (the sums start at +0 and the terms
// are finite), and no branch mispredicts on the masks across an edge, where about half the
// weights are 0 in no regular order. mk.lanes holds per offset (1, x), (y, z), (x, y),
// (z, y), (z, z), mm.
bool usan_compact_from_fast(const SusanMask& mk, const float* wts, double min_compactness) {
#if defined(__SSE2__)
  __m128d a01 = _mm_setzero_pd(), a23 = _mm_setzero_pd();  // (m0, m1x), (m1y, m1z)
  __m128d b01 = _mm_setzero_pd(), b23 = _mm_setzero_pd(), b45 = _mm_setzero_pd();  // (xx, yy), (zz, xy), (xz, yz)
  const double* L = mk.lanes.data();
  const std::size_t M = mk.off.size();
  for (std::size_t m = 0; m < M; ++m, L += 10) {
    const __m128d w = _mm_set1_pd(double(wts[m]));
    const __m128d v01 = _mm_mul_pd(w, _mm_loadu_pd(L));      // (w, w x)
    const __m128d v23 = _mm_mul_pd(w, _mm_loadu_pd(L + 2));  // (w y, w z)
    a01 = _mm_add_pd(a01, v01);
    a23 = _mm_add_pd(a23, v23);
    const __m128d wxy = _mm_shuffle_pd(v01, v23, 1);  // (w x, w y)
    const __m128d wzx = _mm_shuffle_pd(v23, v01, 3);  // (w z, w x)
    b01 = _mm_add_pd(b01, _mm_mul_pd(wxy, _mm_loadu_pd(L + 4)));  // (w x x, w y y)
    b23 = _mm_add_pd(b23, _mm_mul_pd(wzx, _mm_loadu_pd(L + 6)));  // (w z z, w x y)
    b45 = _mm_add_pd(b45, _mm_mul_pd(wxy, _mm_loadu_pd(L + 8)));  // (w x z, w y z)
  }
  double a[4], b[6];
  _mm_storeu_pd(a, a01);
  _mm_storeu_pd(a + 2, a23);
  _mm_storeu_pd(b, b01);
  _mm_storeu_pd(b + 2, b23);
  _mm_storeu_pd(b + 4, b45);
  const double m0 = a[0], mx0 = a[1] / m0, my0 = a[2] / m0, mz0 = a[3] / m0;
  const std::array<double, 3> ev = sym3_eigenvalues(b[0] / m0 - mx0 * mx0, b[1] / m0 - my0 * my0,
                                                    b[2] / m0 - mz0 * mz0, b[3] / m0 - mx0 * my0,
                                                    b[4] / m0 - mx0 * mz0, b[5] / m0 - my0 * mz0);
  return ev[0] >= min_compactness * ev[2];
#else
  return usan_compact_from(mk, wts, min_compactness);
#endif
}

// The USAN shape test of voxel n0 (header), its weights read from the image (the slow
// twin's form; susan_3d keeps the weights of the area sum instead).
bool usan_compact(const Volume<float>& in, const SusanMask& mk, std::uint32_t n0, double min_compactness) {
  const std::int64_t nx = in.nx(), ny = in.ny(), nz = in.nz();
  const SimilarityTable& table = similarity_table();
  const float* d = in.data.data();
  const std::int64_t i = n0 % nx, j = (n0 / nx) % ny, k = n0 / (nx * ny);
  const float I0 = d[n0];
  std::vector<float> w(mk.off.size());
  for (std::size_t m = 0; m < mk.off.size(); ++m) {
    const auto& o = mk.off[m];
    const std::int64_t ii = std::clamp<std::int64_t>(i + o[0], 0, nx - 1);
    const std::int64_t jj = std::clamp<std::int64_t>(j + o[1], 0, ny - 1);
    const std::int64_t kk = std::clamp<std::int64_t>(k + o[2], 0, nz - 1);
    w[m] = table.reference(std::abs(d[ii + nx * (jj + ny * kk)] - I0) * mk.scale);
  }
  return usan_compact_from(mk, w.data(), min_compactness);
}

}  // namespace

Volume<std::uint8_t> susan_band(const Volume<std::uint8_t>& mask, double band_mm) {
  if (!(band_mm >= 0)) throw Error("susan_band: band must be >= 0 mm, got " + std::to_string(band_mm));
  const std::int64_t nx = mask.nx(), ny = mask.ny(), nz = mask.nz();
  int R[3];
  for (int a = 0; a < 3; ++a) R[a] = int(std::floor(band_mm / mask.spacing[a] + 1e-9));
  Volume<std::uint8_t> cur(mask.grid(), uninitialized);
#pragma omp parallel for schedule(static)
  for (std::int64_t n = 0; n < std::int64_t(mask.data.size()); ++n) cur.data[std::size_t(n)] = mask.data[std::size_t(n)] != 0;
  // Separable box dilation: x, then y, then z (a max over the window, borders clipped).
  // Along x per line: the distance to the nearest set voxel before and after each position.
  // Along y and z, whole rows of nx bytes at once: output row q is the OR of the input rows
  // q - R .. q + R (contiguous, vectorised; a strided walk per line cost 0.5 s at 512 x 512 x
  // 216, 28x the time at 256 x 256 x 108 for 8x the voxels: paper/bench_pipeline_2026-12-25.txt).
  if (R[0] > 0) {
    Volume<std::uint8_t> next(mask.grid(), uninitialized);
#pragma omp parallel for schedule(static)
    for (std::int64_t l = 0; l < ny * nz; ++l) {
      const std::uint8_t* src = cur.data.data() + l * nx;
      std::uint8_t* dst = next.data.data() + l * nx;
      std::int64_t last = -(std::int64_t(1) << 40);
      for (std::int64_t q = 0; q < nx; ++q) {
        if (src[q]) last = q;
        dst[q] = q - last <= R[0];
      }
      last = std::int64_t(1) << 40;
      for (std::int64_t q = nx - 1; q >= 0; --q) {
        if (src[q]) last = q;
        if (last - q <= R[0]) dst[q] = 1;
      }
    }
    cur = std::move(next);
  }
  // Rows of nx bytes: n rows along the axis, `row` bytes apart, in `groups` groups `gstride` apart.
  auto rows = [&](std::int64_t n, std::int64_t row, std::int64_t groups, std::int64_t gstride, int r) {
    if (r == 0) return;
    Volume<std::uint8_t> next(mask.grid(), uninitialized);
#pragma omp parallel for schedule(static)
    for (std::int64_t t = 0; t < groups * n; ++t) {
      const std::int64_t g = t / n, q = t % n;
      std::uint8_t* dst = next.data.data() + g * gstride + q * row;
      const std::uint8_t* base = cur.data.data() + g * gstride;
      const std::int64_t lo = std::max<std::int64_t>(0, q - r), hi = std::min<std::int64_t>(n - 1, q + r);
      std::copy(base + lo * row, base + lo * row + row, dst);
      for (std::int64_t b = lo + 1; b <= hi; ++b) {
        const std::uint8_t* src = base + b * row;
        for (std::int64_t i = 0; i < row; ++i) dst[i] |= src[i];
      }
    }
    cur = std::move(next);
  };
  rows(ny, nx, nz, nx * ny, R[1]);   // y: rows of one slice
  rows(nz, nx * ny, 1, 0, R[2]);     // z: whole slices
  return cur;
}

Volume<float> susan_response_reference(const Volume<float>& in, const SusanParams& p) {
  check_params(p);
  const SusanMask mk = make_mask(in, p);
  Volume<float> resp(in.grid(), 0.f);
  for (std::int64_t k = 0; k < in.nz(); ++k)
    for (std::int64_t j = 0; j < in.ny(); ++j)
      for (std::int64_t i = 0; i < in.nx(); ++i) {
        const float n = usan_area<true>(in, mk, i, j, k, std::numeric_limits<float>::infinity());
        if (n < mk.g) resp(i, j, k) = mk.g - n;
      }
  if (p.min_compactness > 0)
    for (std::size_t n = 0; n < resp.data.size(); ++n)
      if (resp.data[n] > 0 && !usan_compact(in, mk, std::uint32_t(n), p.min_compactness)) resp.data[n] = 0;
  return resp;
}

SusanResult susan_3d(const Volume<float>& in, const SusanParams& p, const Volume<std::uint8_t>* where) {
  check_params(p);
  if (in.num_voxels() >= (std::size_t(1) << 32)) throw Error("susan_3d: volume exceeds 32-bit indices");
  if (where && where->grid().dims != in.grid().dims) throw Error("susan_3d: the mask's dimensions differ from the image's");
  const std::int64_t nx = in.nx(), ny = in.ny(), nz = in.nz();
  SusanResult res;
  res.response = Volume<float>(in.grid(), 0.f);
  if (in.data.empty()) return res;

  const SusanMask mk = make_mask(in, p);
  const std::vector<std::array<int, 3>>& off = mk.off;
  res.mask_size = std::uint32_t(off.size());
  const float g = mk.g;
  const double a_star = std::pow(-std::log(p.g_fraction), 1.0 / 6.0);
  const float skip_range = float(a_star * p.t) * (1 - 1e-5f);

  // The min/max skip over every voxel; with a band the early stop does its work.
  std::vector<float> mn, mx;
  if (!where) box_min_max(in, mk.R, mn, mx);
  float* resp = res.response.data.data();
  const std::uint8_t* in_band = where ? where->data.data() : nullptr;
  const bool shape_test = p.min_compactness > 0;

  // The response, and the USAN shape test of every voxel with a response, from the weights
  // its area sum has just computed (a voxel with n < g summed all N terms): the c-weighted
  // covariance of the mask offsets (mm) of a corner's USAN (about an octant) is nearly
  // isotropic, that of an edge or of a thin partial-volume line along an edge is elongated.
  // A response that fails (lambda_min / lambda_max < min_compactness) is stored negated:
  // -resp marks it for the end (0 in the response volume), and as a value <= 0 it is no
  // candidate and suppresses nothing below.
#pragma omp parallel
  {
    std::vector<float> wts(shape_test ? off.size() : 0);
#pragma omp for schedule(dynamic, 8)
    for (std::int64_t q = 0; q < ny * nz; ++q) {
      const std::int64_t j = q % ny, k = q / ny;
      for (std::int64_t i = 0; i < nx; ++i) {
        const std::size_t n0 = std::size_t(i + nx * q);
        if (in_band) {
          if (!in_band[n0]) continue;
        } else if (!(mx[n0] - mn[n0] > skip_range)) {
          continue;  // response exactly 0 (see header)
        }
        const float n = usan_area(in, mk, i, j, k, g, shape_test ? wts.data() : nullptr);
        if (n < g) resp[n0] = !shape_test || usan_compact_from_fast(mk, wts.data(), p.min_compactness) ? g - n : -(g - n);
      }
    }
  }
  std::vector<float>().swap(mn);
  std::vector<float>().swap(mx);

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
  if (!p.with_response) {
    res.response = Volume<float>();
  } else if (shape_test) {
#pragma omp parallel for schedule(static)
    for (std::int64_t n = 0; n < std::int64_t(in.num_voxels()); ++n) resp[n] = std::max(resp[n], 0.f);
  }
  return res;
}

}  // namespace vseg
