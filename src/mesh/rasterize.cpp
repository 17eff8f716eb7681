// Exact rasterisation of tets into voxel centres (the rule and its proof: rasterize.hpp).
#include "mesh/rasterize.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "core/target_clones.hpp"
#include "delaunay/expansion.hpp"
#include "delaunay/predicates.hpp"

// The 4-lane values below (one lane per face) stay inside inline functions.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace vseg {

namespace {

// GCC vector extensions, one lane per face: lane-wise arithmetic performs exactly the scalar
// operations (so every rounding, hence every error bound, is the same); compares give lane
// masks. Two SSE2 halves on baseline x86-64, one AVX2 instruction in the AVX2 clone.
typedef double v4d __attribute__((vector_size(32)));
typedef std::int64_t v4i __attribute__((vector_size(32)));

constexpr double kEps = 0x1p-53;       // unit round-off of double
constexpr double kSnap = 1e-9;         // index coordinates this close to an integer are put on it
constexpr double kMaxCoord = 0x1p40;   // largest index coordinate accepted
constexpr std::size_t kChunk = 4096;   // tets per parallel work item

// Corner order of the four faces (a, b, c) of a positively oriented tet (v0, v1, v2, v3):
// face f is opposite corner f and has that corner on its positive side. Each row is an even
// permutation of (0..3) with f last: orient3d(a, b, c, v_f) = orient3d(v0, v1, v2, v3) > 0.
constexpr int kFace[4][3] = {{1, 3, 2}, {0, 2, 3}, {1, 0, 3}, {0, 1, 2}};

// One component of n = (b - a) x (c - a) exactly: over the axis pair (i, j),
// n = (a_i b_j - a_j b_i) + (b_i c_j - b_j c_i) + (c_i a_j - c_j a_i) (the a_i a_j terms of
// the expanded product cancel). At most 12 terms in h.
int normal_component(const double* a, const double* b, const double* c, int i, int j, double* h) {
  using namespace expansion;
  double m1[4], m2[4], m3[4], s[8];
  const int l1 = two_by_two(a[i], b[j], a[j], b[i], m1);
  const int l2 = two_by_two(b[i], c[j], b[j], c[i], m2);
  const int l3 = two_by_two(c[i], a[j], c[j], a[i], m3);
  const int ls = expansion_sum(l1, m1, l2, m2, s);
  return expansion_sum(ls, s, l3, m3, h);
}

void check_dims(const std::array<std::int64_t, 3>& dims, const char* what) {
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0)
    throw Error(std::string(what) + ": grid dimensions must be positive");
  const double n = double(dims[0]) * double(dims[1]) * double(dims[2]);
  if (n >= 4294967296.0)
    throw Error(std::string(what) + ": grid of 2^32 voxels or more (32-bit voxel indices)");
}

inline bool coordinate_ok(double c) { return std::isfinite(c) && std::fabs(c) <= kMaxCoord; }

// A face of the tet being scanned: its corners (for the exact path), a copy of corner a,
// the floating-point normal m = fl((b - a) x (c - a)) and the static error bound of
//   g~(p) = fl(m_x fl(p_x - a_x) + fl(m_y fl(p_y - a_y) + m_z fl(p_z - a_z)))
// over the tet's bounding box. Error analysis: each of u = b - a, v = c - a, w = p - a is
// rounded once, each 2x2 minor takes two products and a difference, its product with w_x
// one more rounding and the sum of three terms two more; each of the six products
// u_y v_z w_x, ... thus carries at most 8 factors (1 + d), |d| <= eps, so
//   |g~(p) - g(p)| <= gamma_8 sum_x (|u_y v_z| + |u_z v_y|) |w_x|,  gamma_8 = 8 eps / (1 - 8 eps)
// (exact differences on the right; any association of the three-term sum has this bound).
// |w_x| <= the tet's bounding-box extent E_x for every p in that box, and the computed
// products and extents are within a few eps of the exact ones, so 10 eps times the
// floating-point sum with E in place of |w| bounds the error rigorously.
// Two more facts per face, for speed:
//   slope: +1 / -1 when the exact n_x is certainly positive / negative (m_x farther from 0
//     than its error bound 4 eps (1 + 4 eps) (|u_y v_z| + |u_z v_y|), taken as 6 eps (...)),
//     0 when unsure. With a certain slope g is monotone along a row, so one certainly
//     negative value shows a whole half-row outside.
//   axis: >= 0 when a, b, c have the same coordinate `plane` on that axis (a hull face on a
//     side of the box, typically). Then g(p) = n_axis (p_axis - plane) exactly, the other
//     components of n being exactly 0, and n . sigma = n_axis sigma_axis: the exact
//     decision is sign(n_axis) times sign(p_axis - plane), or sigma_axis when p is on the
//     plane (nsign: the exact sign of n_axis, computed once).
struct Face {
  const double *a, *b, *c;
  double ax, ay, az;
  double mx, my, mz;
  double bound;
  int slope;
  int axis, nsign;
  double plane;
};

// The exact decision of face F at voxel centre (i, j, k): out of line, as it is rarely taken.
[[gnu::noinline]] int exact_face(const Face& F, std::int64_t i, std::int64_t j, std::int64_t k,
                                 const std::array<std::int64_t, 3>& dims) {
  const double p[3] = {double(i), double(j), double(k)};
  if (F.axis >= 0) {
    const double c = p[F.axis];
    if (c != F.plane) return c > F.plane ? F.nsign : -F.nsign;
    return F.nsign * perturbation_sign(i, j, k, dims)[std::size_t(F.axis)];
  }
  return face_sign(F.a, F.b, F.c, p, perturbation_sign(i, j, k, dims));
}

// The exact sign of component `axis` of (b - a) x (c - a).
int normal_sign(const double* a, const double* b, const double* c, int axis) {
  double h[12];
  const int n = normal_component(a, b, c, (axis + 1) % 3, (axis + 2) % 3, h);
  return expansion::sign(n, h);
}

// Scans one tet; calls emit(linear index) for every voxel centre in it, ascending.
struct TetScanner {
  std::array<std::int64_t, 3> dims;

  // Returns 0 for a normal tet, 1 for a flat one (nothing emitted), 2 for a reversed one.
  template <class Emit>
  [[gnu::always_inline]] inline int scan(const double* p0, const double* p1, const double* p2, const double* p3,
                                         Emit&& emit) const {
    const double* v[4] = {p0, p1, p2, p3};
    const double o = orient3d(p0, p1, p2, p3);
    if (o == 0) return 1;
    const int kind = o < 0 ? 2 : 0;
    if (o < 0) std::swap(v[2], v[3]);

    double lo[3], hi[3], mag = 0;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(std::min(v[0][a], v[1][a]), std::min(v[2][a], v[3][a]));
      hi[a] = std::max(std::max(v[0][a], v[1][a]), std::max(v[2][a], v[3][a]));
      mag = std::max(mag, std::max(std::fabs(lo[a]), std::fabs(hi[a])));
    }
    // The closed bounding box's lattice points inside the grid (outside it a point is
    // strictly outside the closed tet, so no perturbation can bring it in).
    std::int64_t b0[3], b1[3];
    for (int a = 0; a < 3; ++a) {
      b0[a] = std::max<std::int64_t>(0, std::int64_t(std::ceil(lo[a])));
      b1[a] = std::min<std::int64_t>(dims[a] - 1, std::int64_t(std::floor(hi[a])));
      if (b0[a] > b1[a]) return kind;
    }
    const double ex = hi[0] - lo[0], ey = hi[1] - lo[1], ez = hi[2] - lo[2];

    Face face[4];
    double inv_mx[4];  // 1 / m_x (0 if m_x = 0): the row estimates need no division
    for (int f = 0; f < 4; ++f) {
      Face& F = face[f];
      F.a = v[kFace[f][0]];
      F.b = v[kFace[f][1]];
      F.c = v[kFace[f][2]];
      F.ax = F.a[0];
      F.ay = F.a[1];
      F.az = F.a[2];
      const double ux = F.b[0] - F.ax, uy = F.b[1] - F.ay, uz = F.b[2] - F.az;
      const double vx = F.c[0] - F.ax, vy = F.c[1] - F.ay, vz = F.c[2] - F.az;
      const double x1 = uy * vz, x2 = uz * vy, y1 = uz * vx, y2 = ux * vz, z1 = ux * vy, z2 = uy * vx;
      F.mx = x1 - x2;
      F.my = y1 - y2;
      F.mz = z1 - z2;
      F.bound = 10 * kEps *
                (((std::fabs(x1) + std::fabs(x2)) * ex + (std::fabs(y1) + std::fabs(y2)) * ey) +
                 (std::fabs(z1) + std::fabs(z2)) * ez);
      inv_mx[f] = F.mx != 0 ? 1 / F.mx : 0;
      const double slope_err = 6 * kEps * (std::fabs(x1) + std::fabs(x2));
      F.slope = F.mx > slope_err ? 1 : (F.mx < -slope_err ? -1 : 0);
      F.axis = -1;
      for (int a = 0; a < 3; ++a)
        if (F.a[a] == F.b[a] && F.a[a] == F.c[a]) {
          F.axis = a;
          F.plane = F.a[a];
          F.nsign = normal_sign(F.a, F.b, F.c, a);
        }
    }

    // Cross-section y extents from the edges, each ordered by z: y = p_y + t (q_y - p_y),
    // t = (k - p_z) * (1 / (q_z - p_z)). Each is within 8 eps (|p_y| + |q_y - p_y|) <=
    // 24 eps mag of the exact value (four roundings give t a relative error <= 4.01 eps, and
    // t is in [0, 1]; the product and the sum add two); the
    // margin below is more than twice that, so no lattice point of the closed cross-section
    // is cut off.
    const double margin = 64 * kEps * (mag + 1);
    struct Edge {
      double pz, qz, py, qy, dy, inv_dz;
    };
    Edge edge[6];
    {
      constexpr int kEdge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
      for (int e = 0; e < 6; ++e) {
        const double* p = v[kEdge[e][0]];
        const double* q = v[kEdge[e][1]];
        if (q[2] < p[2]) std::swap(p, q);
        edge[e] = {p[2], q[2], p[1], q[1], q[1] - p[1], p[2] < q[2] ? 1 / (q[2] - p[2]) : 0};
      }
    }

    const std::int64_t nx = dims[0], ny = dims[1];
    v4d MX, AX, MY, AY, MZ, AZ, BOUND, INV;  // the faces' values, a lane each
    for (int f = 0; f < 4; ++f) {
      MX[f] = face[f].mx;
      AX[f] = face[f].ax;
      MY[f] = face[f].my;
      AY[f] = face[f].ay;
      MZ[f] = face[f].mz;
      AZ[f] = face[f].az;
      BOUND[f] = face[f].bound;
      INV[f] = inv_mx[f];
    }
    const v4i slope_pos = MX > 0.0, slope_neg = MX < 0.0, slope_zero = MX == 0.0;
    const v4d minus_inf = {-INFINITY, -INFINITY, -INFINITY, -INFINITY};
    const v4d plus_inf = {INFINITY, INFINITY, INFINITY, INFINITY};
    v4d R{}, RZ{};  // per face: the row part fl(m_y w_y + m_z w_z), the slice's term fl(m_z w_z)
    double r[4];    // R, for the scalar evaluations
    auto value = [&](int f, std::int64_t i) { return face[f].mx * (double(i) - face[f].ax) + r[f]; };
    auto certain_in = [&](std::int64_t i) {
      const v4i ok = MX * (double(i) - AX) + R > BOUND;  // value(f, i) > bound, four at once
      return (ok[0] & ok[1] & ok[2] & ok[3]) != 0;
    };
    auto inside = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
      for (int f = 0; f < 4; ++f) {
        const double g = value(f, i);
        if (g > face[f].bound) continue;
        if (g < -face[f].bound || exact_face(face[f], i, j, k, dims) < 0) return false;
      }
      return true;
    };
    // True when one face is certainly negative at both ends of [i0, i1] (hence on all of it
    // as g is affine). Face `first` (the one that bounds the estimate on that side) is tried
    // first, at the end `near` alone when its slope makes g decrease away from there.
    auto outside_range = [&](std::int64_t i0, std::int64_t i1, int first, std::int64_t near, int away) {
      if (first >= 0) {
        const Face& F = face[first];
        if (value(first, near) < -F.bound && (F.slope * away < 0 || value(first, i0 + i1 - near) < -F.bound))
          return true;
      }
      for (int f = 0; f < 4; ++f)
        if (f != first && value(f, i0) < -face[f].bound && value(f, i1) < -face[f].bound) return true;
      return false;
    };
    auto test_range = [&](std::int64_t i0, std::int64_t i1, std::int64_t j, std::int64_t k, std::size_t row) {
      for (std::int64_t i = i0; i <= i1; ++i)
        if (inside(i, j, k)) emit(std::uint32_t(std::size_t(i) + row));
    };

    for (std::int64_t k = b0[2]; k <= b1[2]; ++k) {
      const double kd = double(k);
      double ylo = INFINITY, yhi = -INFINITY;
      for (const Edge& e : edge) {
        if (!(e.pz <= kd && kd <= e.qz)) continue;
        if (e.pz == e.qz) {
          ylo = std::min(ylo, std::min(e.py, e.qy));
          yhi = std::max(yhi, std::max(e.py, e.qy));
        } else {
          const double y = e.py + ((kd - e.pz) * e.inv_dz) * e.dy;
          ylo = std::min(ylo, y);
          yhi = std::max(yhi, y);
        }
      }
      if (!(ylo <= yhi)) continue;
      RZ = MZ * (kd - AZ);
      const std::int64_t j0 = std::max(b0[1], std::int64_t(std::ceil(ylo - margin)));
      const std::int64_t j1 = std::min(b1[1], std::int64_t(std::floor(yhi + margin)));
      for (std::int64_t j = j0; j <= j1; ++j) {
        // Row part of each face value, and the x interval where the estimates are positive.
        R = MY * (double(j) - AY) + RZ;
        __builtin_memcpy(r, &R, sizeof r);
        const v4d X = AX - R * INV;
        const v4d XL = slope_pos ? X : minus_inf, XH = slope_neg ? X : plus_inf;
        const v4i none = slope_zero & (R < 0.0);
        const double xlo = std::max(std::max(XL[0], XL[1]), std::max(XL[2], XL[3]));
        const double xhi = std::min(std::min(XH[0], XH[1]), std::min(XH[2], XH[3]));
        const bool empty = (none[0] | none[1] | none[2] | none[3]) != 0;
        // The face that bounds the estimate on the left (XL = xlo) or right, -1 if none.
        auto bounding = [](const v4d& lanes, double x) {
          if (std::isinf(x)) return -1;
          return lanes[0] == x ? 0 : (lanes[1] == x ? 1 : (lanes[2] == x ? 2 : 3));
        };
        // [x0, x1]: the estimate within [b0, b1]. Left [b0, x0 - 1] and right [x1 + 1, b1]
        // are shown outside in one or two evaluations, or else tested point by point.
        std::int64_t x0, x1;
        if (empty || !(xlo <= xhi)) {
          x0 = b0[0];
          x1 = b0[0] - 1;
        } else {
          x0 = std::int64_t(std::clamp(std::ceil(xlo), double(b0[0]), double(b1[0] + 1)));
          x1 = std::max(x0 - 1, std::int64_t(std::clamp(std::floor(xhi), double(b0[0] - 1), double(b1[0]))));
        }
        const std::size_t row = std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * std::size_t(k));
        if (b0[0] <= x0 - 1 && !outside_range(b0[0], x0 - 1, bounding(XL, xlo), x0 - 1, -1))
          test_range(b0[0], x0 - 1, j, k, row);
        // The estimate: points tested one by one from each end up to the first that all four
        // faces put certainly inside; everything between two such points is inside (the
        // exact g are affine, positive at both).
        std::int64_t a = x0;
        while (a <= x1 && !certain_in(a)) {
          if (inside(a, j, k)) emit(std::uint32_t(std::size_t(a) + row));
          ++a;
        }
        if (a <= x1) {
          std::int64_t b = x1;
          while (b > a && !certain_in(b)) --b;
          for (std::int64_t i = a; i <= b; ++i) emit(std::uint32_t(std::size_t(i) + row));
          test_range(b + 1, x1, j, k, row);
        }
        if (x1 + 1 <= b1[0] && !outside_range(x1 + 1, b1[0], bounding(XH, xhi), x1 + 1, 1))
          test_range(x1 + 1, b1[0], j, k, row);
      }
    }
    return kind;
  }
};

// Tets [t0, t1): their voxels appended to buf, their counts in count[t - t0]. Compiled for
// AVX2 and the baseline (core/target_clones.hpp; the scan is inlined into each clone).
VSEG_CLONES_AVX2 void scan_chunk(const TetScanner& scanner, const double* xyz, const std::uint32_t* tet,
                                 std::size_t t0, std::size_t t1, UninitVector<std::uint32_t>& buf,
                                 std::uint64_t* count, std::size_t& flat, std::size_t& reversed) {
  for (std::size_t t = t0; t < t1; ++t) {
    const std::uint32_t* tv = &tet[4 * t];
    const std::size_t before = buf.size();
    const int kind = scanner.scan(xyz + 3 * std::size_t(tv[0]), xyz + 3 * std::size_t(tv[1]),
                                  xyz + 3 * std::size_t(tv[2]), xyz + 3 * std::size_t(tv[3]),
                                  [&](std::uint32_t voxel) { buf.push_back(voxel); });
    flat += kind == 1;
    reversed += kind == 2;
    count[t - t0] = buf.size() - before;
  }
}

}  // namespace

std::vector<double> index_coordinates(const Points& points, const Grid& grid) {
  const std::size_t n = points.size();
  std::vector<double> ijk(3 * n);
  // Grid::world_to_index with the inverse computed once (the same operations per point).
  const Mat3 inv = inverse(grid.direction);
  bool bad = false;
#pragma omp parallel for schedule(static) reduction(|| : bad)
  for (std::size_t v = 0; v < n; ++v) {
    const Vec3 q = inv * (Vec3{points.x[v], points.y[v], points.z[v]} - grid.origin);
    const double c[3] = {q.x / grid.spacing.x, q.y / grid.spacing.y, q.z / grid.spacing.z};
    for (int a = 0; a < 3; ++a) {
      double x = c[a];
      const double r = std::nearbyint(x);
      if (std::fabs(x - r) <= kSnap) x = r + 0.0;  // + 0.0: no negative zero
      if (!coordinate_ok(x)) bad = true;
      ijk[3 * v + std::size_t(a)] = x;
    }
  }
  if (bad) throw Error("rasterize: a mesh point is not finite or too far from the grid (|index| > 2^40)");
  return ijk;
}

std::array<int, 3> perturbation_sign(std::int64_t i, std::int64_t j, std::int64_t k,
                                     const std::array<std::int64_t, 3>& dims) {
  return {2 * i <= dims[0] - 1 ? 1 : -1, 2 * j <= dims[1] - 1 ? 1 : -1, 2 * k <= dims[2] - 1 ? 1 : -1};
}

namespace {

// q - base as exact doubles, or false when one difference is not representable.
bool exact_difference3(const double* q, const double* base, double* out) {
  for (int a = 0; a < 3; ++a) {
    double x, y;
    expansion::two_diff(q[a], base[a], x, y);
    if (y != 0) return false;
    out[a] = x;
  }
  return true;
}

}  // namespace

int face_sign(const double* a, const double* b, const double* c, const double* p, const std::array<int, 3>& sigma) {
  using namespace expansion;
  // A cyclic rotation of the face changes neither g nor n. From a corner whose two edge
  // vectors are exact doubles (a corner of the box, or lattice-like input, typically) both
  // are cheap: orient3d's exact stage then works on exact differences, and each component
  // of n is one 2x2 minor of the edge vectors.
  const double* f[3] = {a, b, c};
  double u[3], v[3];
  int base = -1;
  for (int r = 0; r < 3 && base < 0; ++r)
    if (exact_difference3(f[(r + 1) % 3], f[r], u) && exact_difference3(f[(r + 2) % 3], f[r], v)) base = r;
  const double o = base < 0 ? orient3d(a, b, c, p) : orient3d(f[base], f[(base + 1) % 3], f[(base + 2) % 3], p);
  if (o != 0) return o > 0 ? 1 : -1;
  // g(p) = 0: the eps term n . sigma, then n_x (eps^2), then n_y (eps^3).
  double nx[12], ny[12], nz[12], sx[12], sy[12], sz[12], sxy[24], all[36];
  int lx, ly, lz;
  if (base >= 0) {
    lx = two_by_two(u[1], v[2], u[2], v[1], nx);
    ly = two_by_two(u[2], v[0], u[0], v[2], ny);
    lz = two_by_two(u[0], v[1], u[1], v[0], nz);
  } else {
    lx = normal_component(a, b, c, 1, 2, nx);
    ly = normal_component(a, b, c, 2, 0, ny);
    lz = normal_component(a, b, c, 0, 1, nz);
  }
  for (int t = 0; t < lx; ++t) sx[t] = sigma[0] * nx[t];
  for (int t = 0; t < ly; ++t) sy[t] = sigma[1] * ny[t];
  for (int t = 0; t < lz; ++t) sz[t] = sigma[2] * nz[t];
  const int lxy = expansion_sum(lx, sx, ly, sy, sxy);
  const int ls = expansion_sum(lxy, sxy, lz, sz, all);
  if (int s = sign(ls, all)) return s;
  if (int s = sign(lx, nx)) return s;
  return sign(ly, ny);
}

bool voxel_in_tet(const double* a, const double* b, const double* c, const double* d, std::int64_t i,
                  std::int64_t j, std::int64_t k, const std::array<std::int64_t, 3>& dims) {
  const double* v[4] = {a, b, c, d};
  const double o = orient3d(a, b, c, d);
  if (o == 0) return false;
  if (o < 0) std::swap(v[2], v[3]);
  const double p[3] = {double(i), double(j), double(k)};
  const std::array<int, 3> sigma = perturbation_sign(i, j, k, dims);
  for (const auto& f : kFace)
    if (face_sign(v[f[0]], v[f[1]], v[f[2]], p, sigma) < 0) return false;
  return true;
}

TetVoxels rasterize_index_space(const std::vector<double>& ijk, const std::vector<std::uint32_t>& tet,
                                const std::array<std::int64_t, 3>& dims) {
  check_dims(dims, "rasterize");
  if (ijk.size() % 3 != 0 || tet.size() % 4 != 0) throw Error("rasterize: coordinate or tet array of bad length");
  const std::size_t nv = ijk.size() / 3, nt = tet.size() / 4;
  for (std::uint32_t id : tet)
    if (id >= nv) throw Error("rasterize: tet vertex id " + std::to_string(id) + " out of range");
  for (double c : ijk)
    if (!coordinate_ok(c) || (c != 0 && std::fabs(c) < 0x1p-100))
      throw Error("rasterize: index coordinate out of the exact range");

  // Each thread appends the voxels of the chunks it takes to its own buffer and notes
  // where each chunk's run starts; the runs are then copied out in chunk order, so the
  // result does not depend on the schedule. Counts go straight to begin[t + 1].
  TetVoxels out;
  out.dims = dims;
  out.begin.resize(nt + 1);
  out.begin[0] = 0;
  const std::size_t nchunks = (nt + kChunk - 1) / kChunk;
  const int nthreads = omp_get_max_threads();
  std::vector<UninitVector<std::uint32_t>> buffers(static_cast<std::size_t>(nthreads));
  struct Run {
    int thread;
    std::size_t offset;
  };
  std::vector<Run> runs(nchunks);
  std::size_t flat = 0, reversed = 0;
  const TetScanner scanner{dims};
  const double* xyz = ijk.data();
#pragma omp parallel num_threads(nthreads) reduction(+ : flat, reversed)
  {
    UninitVector<std::uint32_t>& buf = buffers[std::size_t(omp_get_thread_num())];
    buf.reserve(8 * nt / std::size_t(omp_get_num_threads()) + 1024);
#pragma omp for schedule(dynamic, 1)
    for (std::size_t c = 0; c < nchunks; ++c) {
      runs[c] = {omp_get_thread_num(), buf.size()};
      const std::size_t t0 = c * kChunk, t1 = std::min(nt, t0 + kChunk);
      scan_chunk(scanner, xyz, tet.data(), t0, t1, buf, &out.begin[t0 + 1], flat, reversed);  // counts for now
    }
  }
  out.flat_tets = flat;
  out.reversed_tets = reversed;
  for (std::size_t t = 0; t < nt; ++t) out.begin[t + 1] += out.begin[t];
  out.voxel.resize(out.begin[nt]);
#pragma omp parallel for schedule(dynamic, 1) num_threads(nthreads)
  for (std::size_t c = 0; c < nchunks; ++c) {
    const std::size_t t0 = c * kChunk, t1 = std::min(nt, t0 + kChunk);
    const std::uint32_t* src = buffers[std::size_t(runs[c].thread)].data() + runs[c].offset;
    std::copy(src, src + (out.begin[t1] - out.begin[t0]), out.voxel.begin() + std::ptrdiff_t(out.begin[t0]));
  }
  return out;
}

TetVoxels rasterize(const TetMesh& mesh, const Grid& grid) {
  return rasterize_index_space(index_coordinates(mesh.points, grid), mesh.tet, grid.dims);
}

Volume<std::int32_t> tet_of_voxel(const TetVoxels& tv, const Grid& grid) {
  if (grid.dims != tv.dims) throw Error("tet_of_voxel: grid dimensions differ from the rasterised grid");
  const std::size_t nt = tv.num_tets();
  if (nt > std::size_t(INT32_MAX)) throw Error("tet_of_voxel: more than 2^31 - 1 tets");
  Volume<std::int32_t> out(grid, uninitialized);
  std::int32_t* data = out.data.data();
  const std::size_t nvox = out.data.size();
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (std::size_t n = 0; n < nvox; ++n) data[n] = -1;
#pragma omp for schedule(dynamic, 4096)
    for (std::size_t t = 0; t < nt; ++t) {
      const std::int32_t id = std::int32_t(t);
      for (std::uint64_t e = tv.begin[t]; e < tv.begin[t + 1]; ++e) {
        std::atomic_ref<std::int32_t> cell(data[tv.voxel[e]]);
        std::int32_t cur = cell.load(std::memory_order_relaxed);
        while (cur < id && !cell.compare_exchange_weak(cur, id, std::memory_order_relaxed)) {
        }
      }
    }
  }
  return out;
}

Volume<std::int32_t> labels_to_volume(const std::vector<std::int32_t>& tet_labels,
                                      const Volume<std::int32_t>& tov, std::int32_t outside) {
  Volume<std::int32_t> out(tov.grid(), uninitialized);
  const std::size_t nvox = out.data.size(), nt = tet_labels.size();
  bool bad = false;
#pragma omp parallel for schedule(static) reduction(|| : bad)
  for (std::size_t n = 0; n < nvox; ++n) {
    const std::int32_t t = tov.data[n];
    if (t >= 0 && std::size_t(t) >= nt) bad = true;
    out.data[n] = t < 0 || std::size_t(t) >= nt ? outside : tet_labels[std::size_t(t)];
  }
  if (bad) throw Error("labels_to_volume: a voxel's tet id is beyond the tet labels");
  return out;
}

Volume<std::int32_t> labels_to_volume(const std::vector<std::int32_t>& tet_labels, const TetVoxels& tv,
                                      const Grid& grid, std::int32_t outside) {
  if (tet_labels.size() != tv.num_tets())
    throw Error("labels_to_volume: " + std::to_string(tet_labels.size()) + " labels for " +
                std::to_string(tv.num_tets()) + " tets");
  return labels_to_volume(tet_labels, tet_of_voxel(tv, grid), outside);
}

std::int32_t label_at_centroid(const Volume<std::int32_t>& labels, const TetMesh& mesh, std::size_t t, const Mat3& inv) {
  Vec3 c{0, 0, 0};
  for (int q = 0; q < 4; ++q) c += mesh.points[mesh.tet[4 * t + std::size_t(q)]];
  const Vec3 w = inv * (0.25 * c - labels.origin);
  const double idx[3] = {w.x / labels.spacing.x, w.y / labels.spacing.y, w.z / labels.spacing.z};
  const std::int64_t n[3] = {labels.nx(), labels.ny(), labels.nz()};
  std::int64_t ii[3];
  for (int a = 0; a < 3; ++a) {
    const double r = std::floor(idx[a] + 0.5);
    ii[a] = !(r > 0) ? 0 : (r >= double(n[a] - 1) ? n[a] - 1 : std::int64_t(r));
  }
  return labels(ii[0], ii[1], ii[2]);
}

TetLabels majority_labels(const TetVoxels& tv, const Volume<std::int32_t>& labels, const TetMesh& mesh) {
  if (labels.dims != tv.dims) throw Error("majority_labels: label volume dimensions differ from the rasterised grid");
  const std::size_t nt = tv.num_tets();
  if (mesh.num_tets() != nt) throw Error("majority_labels: the mesh is not the one rasterised");
  TetLabels out;
  out.label.resize(nt);
  out.from_nearest.assign(nt, 0);
  const Mat3 inv = inverse(labels.direction);
  std::size_t nearest = 0;
#pragma omp parallel reduction(+ : nearest)
  {
    std::vector<std::int32_t> scratch;
#pragma omp for schedule(dynamic, 4096)
    for (std::size_t t = 0; t < nt; ++t) {
      const std::uint64_t e0 = tv.begin[t], e1 = tv.begin[t + 1];
      if (e0 == e1) {
        out.label[t] = label_at_centroid(labels, mesh, t, inv);
        out.from_nearest[t] = 1;
        ++nearest;
        continue;
      }
      scratch.clear();
      for (std::uint64_t e = e0; e < e1; ++e) scratch.push_back(labels.data[tv.voxel[e]]);
      std::sort(scratch.begin(), scratch.end());
      std::int32_t best = scratch[0];
      std::size_t best_count = 0;
      for (std::size_t s = 0; s < scratch.size();) {
        std::size_t u = s;
        while (u < scratch.size() && scratch[u] == scratch[s]) ++u;
        if (u - s > best_count) {  // strictly more: ties keep the smaller label
          best_count = u - s;
          best = scratch[s];
        }
        s = u;
      }
      out.label[t] = best;
    }
  }
  out.num_from_nearest = nearest;
  return out;
}

}  // namespace vseg
