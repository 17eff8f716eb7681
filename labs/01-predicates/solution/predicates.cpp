// Lab 01, reference solution. Written for reading: the exact predicates build their
// expansions the straightforward way (no adaptive stages between the filter and the full
// exact evaluation), so they are much slower than the engine's (delaunay/predicates.cpp).
#include <cmath>
#include <vector>

#include "common/lab.hpp"
#include "delaunay/expansion.hpp"
#include "lab.hpp"

namespace lab01 {
namespace ex = vseg::expansion;

namespace {

constexpr double kEps = 0x1p-53;
constexpr double kOrientBound = (7.0 + 56.0 * kEps) * kEps;
constexpr double kInsphereBound = (16.0 + 224.0 * kEps) * kEps;

using Expansion = std::vector<double>;

Expansion sum(const Expansion& e, const Expansion& f) {
  Expansion h(e.size() + f.size());
  h.resize(std::size_t(ex::expansion_sum(int(e.size()), e.data(), int(f.size()), f.data(), h.data())));
  return h;
}
Expansion negated(Expansion e) {
  ex::negate(int(e.size()), e.data());
  return e;
}
Expansion scaled(const Expansion& e, double b) {
  Expansion h(2 * e.size());
  h.resize(std::size_t(ex::scale_expansion(int(e.size()), e.data(), b, h.data())));
  return h;
}
Expansion product(const Expansion& e, const Expansion& f) {
  Expansion h(2 * e.size() * f.size()), work(4 * e.size() * f.size());
  h.resize(std::size_t(ex::expansion_product(int(e.size()), e.data(), int(f.size()), f.data(), h.data(), work.data())));
  return h;
}
// p q - r s, exactly.
Expansion minor2(double p, double q, double r, double s) {
  double x, y, u, v;
  ex::two_product(p, q, x, y);
  ex::two_product(r, s, u, v);
  return sum(Expansion{y, x}, Expansion{-v, -u});
}
// det [p ; q ; r] (rows), exactly: expansion along the first column.
Expansion det3(const double* p, const double* q, const double* r) {
  const Expansion m0 = minor2(q[1], r[2], q[2], r[1]);
  const Expansion m1 = minor2(q[0], r[2], q[2], r[0]);
  const Expansion m2 = minor2(q[0], r[1], q[1], r[0]);
  return sum(sum(scaled(m0, p[0]), negated(scaled(m1, p[1]))), scaled(m2, p[2]));
}
// orient3d as an exact expansion, from the original coordinates.
Expansion orient3d_expansion(const double* a, const double* b, const double* c, const double* d) {
  return sum(sum(det3(b, c, d), negated(det3(a, c, d))), sum(det3(a, b, d), negated(det3(a, b, c))));
}
// |p|^2, exactly.
Expansion lift(const double* p) {
  Expansion w{0.0};
  for (int k = 0; k < 3; ++k) {
    double x, y;
    ex::two_product(p[k], p[k], x, y);
    w = sum(w, Expansion{y, x});
  }
  return w;
}
int sign_of(const Expansion& e) { return ex::sign(int(e.size()), e.data()); }

}  // namespace

double orient3d_naive(const double* a, const double* b, const double* c, const double* d) {
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  return ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx);
}

double insphere_naive(const double* a, const double* b, const double* c, const double* d, const double* e) {
  const double ax = a[0] - e[0], ay = a[1] - e[1], az = a[2] - e[2];
  const double bx = b[0] - e[0], by = b[1] - e[1], bz = b[2] - e[2];
  const double cx = c[0] - e[0], cy = c[1] - e[1], cz = c[2] - e[2];
  const double dx = d[0] - e[0], dy = d[1] - e[1], dz = d[2] - e[2];
  const double ab = ax * by - bx * ay, ac = ax * cy - cx * ay, ad = ax * dy - dx * ay;
  const double bc = bx * cy - cx * by, bd = bx * dy - dx * by, cd = cx * dy - dx * cy;
  const double abc = az * bc - bz * ac + cz * ab, abd = az * bd - bz * ad + dz * ab;
  const double acd = az * cd - cz * ad + dz * ac, bcd = bz * cd - cz * bd + dz * bc;
  const double la = ax * ax + ay * ay + az * az, lb = bx * bx + by * by + bz * bz;
  const double lc = cx * cx + cy * cy + cz * cz, ld = dx * dx + dy * dy + dz * dz;
  // D = det [p - e, |p - e|^2] along the lift column; insphere = -D.
  const double D = (ld * abc - lc * abd) + (lb * acd - la * bcd);
  return -D;
}

int orient3d_exact(const double* a, const double* b, const double* c, const double* d) {
  return sign_of(orient3d_expansion(a, b, c, d));
}

int insphere_exact(const double* a, const double* b, const double* c, const double* d, const double* e) {
  const double* p[5] = {a, b, c, d, e};
  Expansion total{0.0};
  for (int i = 0; i < 5; ++i) {
    const double* q[4];
    for (int j = 0, n = 0; j < 5; ++j)
      if (j != i) q[n++] = p[j];
    Expansion term = product(lift(p[i]), orient3d_expansion(q[0], q[1], q[2], q[3]));
    // coefficient (-1)^(i+1) for i = 0..4: -, +, -, +, -
    total = sum(total, i % 2 == 0 ? negated(term) : term);
  }
  return sign_of(total);
}

int orient3d_filtered(const double* a, const double* b, const double* c, const double* d, FilterStats* stats) {
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  const double m0a = vy * wz, m0b = vz * wy, m1a = vx * wz, m1b = vz * wx, m2a = vx * wy, m2b = vy * wx;
  const double det = ux * (m0a - m0b) - uy * (m1a - m1b) + uz * (m2a - m2b);
  const double permanent = std::fabs(ux) * (std::fabs(m0a) + std::fabs(m0b)) +
                           std::fabs(uy) * (std::fabs(m1a) + std::fabs(m1b)) +
                           std::fabs(uz) * (std::fabs(m2a) + std::fabs(m2b));
  if (stats) ++stats->calls;
  if (std::fabs(det) > kOrientBound * permanent) return (det > 0) - (det < 0);
  if (stats) ++stats->exact;
  return orient3d_exact(a, b, c, d);
}

int insphere_filtered(const double* a, const double* b, const double* c, const double* d, const double* e,
                      FilterStats* stats) {
  const double ax = a[0] - e[0], ay = a[1] - e[1], az = a[2] - e[2];
  const double bx = b[0] - e[0], by = b[1] - e[1], bz = b[2] - e[2];
  const double cx = c[0] - e[0], cy = c[1] - e[1], cz = c[2] - e[2];
  const double dx = d[0] - e[0], dy = d[1] - e[1], dz = d[2] - e[2];
  // 2 x 2 minors p_x q_y - q_x p_y, and their permanents
  auto m = [](double px, double py, double qx, double qy, double& perm) {
    const double s = px * qy, t = qx * py;
    perm = std::fabs(s) + std::fabs(t);
    return s - t;
  };
  double pab, pac, pad, pbc, pbd, pcd;
  const double ab = m(ax, ay, bx, by, pab), ac = m(ax, ay, cx, cy, pac), ad = m(ax, ay, dx, dy, pad);
  const double bc = m(bx, by, cx, cy, pbc), bd = m(bx, by, dx, dy, pbd), cd = m(cx, cy, dx, dy, pcd);
  const double abc = az * bc - bz * ac + cz * ab, abd = az * bd - bz * ad + dz * ab;
  const double acd = az * cd - cz * ad + dz * ac, bcd = bz * cd - cz * bd + dz * bc;
  const double Aaz = std::fabs(az), Abz = std::fabs(bz), Acz = std::fabs(cz), Adz = std::fabs(dz);
  const double pabc = Aaz * pbc + Abz * pac + Acz * pab, pabd = Aaz * pbd + Abz * pad + Adz * pab;
  const double pacd = Aaz * pcd + Acz * pad + Adz * pac, pbcd = Abz * pcd + Acz * pbd + Adz * pbc;
  const double la = ax * ax + ay * ay + az * az, lb = bx * bx + by * by + bz * bz;
  const double lc = cx * cx + cy * cy + cz * cz, ld = dx * dx + dy * dy + dz * dz;
  const double D = (ld * abc - lc * abd) + (lb * acd - la * bcd);
  const double permanent = (ld * pabc + lc * pabd) + (lb * pacd + la * pbcd);
  if (stats) ++stats->calls;
  if (std::fabs(D) > kInsphereBound * permanent) return (D < 0) - (D > 0);  // insphere = -D
  if (stats) ++stats->exact;
  return insphere_exact(a, b, c, d, e);
}

}  // namespace lab01
