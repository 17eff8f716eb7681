// Stages B and C of orient3d / insphere, simulation of simplicity, and the counters.
// Stage A (the filter) is inline in predicates.hpp; the math is in its header comment.
#include "delaunay/predicates.hpp"

#include <algorithm>
#include <atomic>

#include "delaunay/expansion.hpp"

namespace vseg {

using namespace expansion;

// ---- counters ---------------------------------------------------------------------
namespace {
std::atomic<std::uint64_t> g_orient_calls{0}, g_orient_exact{0}, g_insphere_calls{0}, g_insphere_exact{0},
    g_insphere_zero{0};
}  // namespace

namespace detail {
void count_orient3d(bool exact) {
  g_orient_calls.fetch_add(1, std::memory_order_relaxed);
  if (exact) g_orient_exact.fetch_add(1, std::memory_order_relaxed);
}
void count_insphere(bool exact) {
  g_insphere_calls.fetch_add(1, std::memory_order_relaxed);
  if (exact) g_insphere_exact.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace detail

PredicateCounters predicate_counters() {
  PredicateCounters c;
  c.orient3d_calls = g_orient_calls.load();
  c.orient3d_exact = g_orient_exact.load();
  c.insphere_calls = g_insphere_calls.load();
  c.insphere_exact = g_insphere_exact.load();
  c.insphere_zero = g_insphere_zero.load();
  return c;
}
void reset_predicate_counters() {
  g_orient_calls = 0;
  g_orient_exact = 0;
  g_insphere_calls = 0;
  g_insphere_exact = 0;
  g_insphere_zero = 0;
}
bool predicate_counters_enabled() {
#ifdef VSEG_PREDICATE_COUNTERS
  return true;
#else
  return false;
#endif
}

// ---- exact building blocks ----------------------------------------------------------
namespace {

// m(p, q) = p_x q_y - q_x p_y over the coordinate pair (i, j); <= 4 terms.
inline int minor2(const double* p, const double* q, int i, int j, double* h) {
  return two_by_two(p[i], q[j], q[i], p[j], h);
}

// det [p ; q ; r] (rows of 3 doubles) = p_z m(q,r) - q_z m(p,r) + r_z m(p,q); <= 24 terms.
int det3_exact(const double* p, const double* q, const double* r, double* h) {
  double mqr[4], mpr[4], mpq[4], t1[8], t2[8], t3[8], s[16];
  const int lqr = minor2(q, r, 0, 1, mqr);
  const int lpr = minor2(p, r, 0, 1, mpr);
  const int lpq = minor2(p, q, 0, 1, mpq);
  const int l1 = scale_expansion(lqr, mqr, p[2], t1);
  const int l2 = scale_expansion(lpr, mpr, -q[2], t2);
  const int l3 = scale_expansion(lpq, mpq, r[2], t3);
  const int ls = expansion_sum(l1, t1, l2, t2, s);
  return expansion_sum(ls, s, l3, t3, h);
}

// |p|^2 = px^2 + py^2 + pz^2 exactly; <= 6 terms.
int lift_exact(const double* p, double* h) {
  double x[2], y[2], z[2], s[4];
  two_product(p[0], p[0], x[1], x[0]);
  two_product(p[1], p[1], y[1], y[0]);
  two_product(p[2], p[2], z[1], z[0]);
  const int ls = expansion_sum(2, x, 2, y, s);
  return expansion_sum(ls, s, 2, z, h);
}

// orient3d(p, q, r, s) = D3(q,r,s) - D3(p,r,s) + D3(p,q,s) - D3(p,q,r) from the original
// coordinates (the 4x4 [x y z 1] determinant expanded along its last column); <= 96 terms.
int orient3d_expansion(const double* p, const double* q, const double* r, const double* s, double* h) {
  double d1[24], d2[24], d3[24], d4[24], s12[48], s34[48];
  const int l1 = det3_exact(q, r, s, d1);
  const int l2 = det3_exact(p, r, s, d2);
  const int l3 = det3_exact(p, q, s, d3);
  const int l4 = det3_exact(p, q, r, d4);
  negate(l2, d2);
  negate(l4, d4);
  const int l12 = expansion_sum(l1, d1, l2, d2, s12);
  const int l34 = expansion_sum(l3, d3, l4, d4, s34);
  return expansion_sum(l12, s12, l34, s34, h);
}

// The exact differences p - e, or false if one of them is not representable.
inline bool exact_difference(const double* p, const double* e, double* out) {
  for (int i = 0; i < 3; ++i) {
    double x, y;
    two_diff(p[i], e[i], x, y);
    if (y != 0) return false;
    out[i] = x;
  }
  return true;
}

// Small-integer fast path of stage B: all differences are integers of magnitude <= 2^10
// (lattice input such as voxel indices). Every intermediate of the determinants below is
// then an integer below 2^57, so 64-bit integer arithmetic is exact.
inline bool small_integers(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!(std::fabs(v[i]) <= 1024.0) || v[i] != double(std::int64_t(v[i]))) return false;
  return true;
}

// The perturbed sign of insphere(p_0..p_4) when it is exactly 0. D(eps) = D + sum_k eps_k C_k
// with C_k = (-1)^(k+1) orient3d(the four points other than p_k), k = 1..5 (1-based), and
// insphere = -D: visit the points by decreasing id (the largest eps first) and return the
// sign of the first nonzero cofactor. orient_without(k) is the sign of that orient3d
// (0-based k).
// (A selection of the next largest id, not std::sort: on lattice input this runs for a large
// share of all insphere calls, and the sort made grid builds measurably slower,
// paper/delaunay_measurements.md.)
template <class OrientWithout>
inline int sos_sign(const std::uint32_t* ids, OrientWithout orient_without) {
  bool used[5] = {false, false, false, false, false};
  for (int r = 0; r < 5; ++r) {
    int k = -1;  // the largest id not yet visited
    for (int i = 0; i < 5; ++i)
      if (!used[i] && (k < 0 || ids[i] > ids[k])) k = i;
    used[k] = true;
    const int o = orient_without(k);
    if (o != 0) return (k % 2 == 0) ? -o : o;  // 0-based k even <=> 1-based k odd: C_k = +o
  }
  return 0;
}

// The small-integer insphere of stage B (see small_integers): r[k] = p_k - e for
// p = a, b, c, d, the four 3x3 minors m[k] = det of the rows other than k (in order), and
// D = (L_d M(a,b,c) - L_c M(a,b,d)) + (L_b M(a,c,d) - L_a M(b,c,d)), insphere = -D.
// m[k] are the orient3d of the tets through e:  orient3d(p, q, s, e) = -det[p-e; q-e; s-e],
// so they also resolve an exact zero by simulation of simplicity (sos() below).
struct LatticeInsphere {
  std::int64_t m[4];  // m[0] = M(b,c,d), m[1] = M(a,c,d), m[2] = M(a,b,d), m[3] = M(a,b,c)
  std::int64_t det;
  explicit LatticeInsphere(const double* all) {
    std::int64_t r[4][3], lift[4];
    for (int k = 0; k < 4; ++k) {
      for (int i = 0; i < 3; ++i) r[k][i] = std::int64_t(all[3 * k + i]);
      lift[k] = r[k][0] * r[k][0] + r[k][1] * r[k][1] + r[k][2] * r[k][2];
    }
    // M(p,q,s) = p_z m_qs - q_z m_ps + s_z m_pq with m_pq = p_x q_y - q_x p_y
    auto m2 = [&](int p, int q) { return r[p][0] * r[q][1] - r[q][0] * r[p][1]; };
    auto m3 = [&](int p, int q, int s3) { return r[p][2] * m2(q, s3) - r[q][2] * m2(p, s3) + r[s3][2] * m2(p, q); };
    m[0] = m3(1, 2, 3);
    m[1] = m3(0, 2, 3);
    m[2] = m3(0, 1, 3);
    m[3] = m3(0, 1, 2);
    det = (lift[3] * m[3] - lift[2] * m[2]) + (lift[1] * m[1] - lift[0] * m[0]);
  }
  // The perturbed sign of insphere when det == 0, as insphere_sos_zero computes it, from
  // the minors instead of five orient3d calls: the cofactor of point k (0-based, a..e) is
  // orient3d of the other four: -m[k] for k < 4 (they and e), and for k = 4 orient3d(a,b,c,d)
  // = m[0] - m[1] + m[2] - m[3] (the 4x4 [r_k 1] determinant expanded along its ones).
  int sos(const std::uint32_t* ids) const {
    return sos_sign(ids, [&](int k) {
      const std::int64_t o = k < 4 ? -m[k] : m[0] - m[1] + m[2] - m[3];
      return (o > 0) - (o < 0);
    });
  }
};

}  // namespace

int orient3d_exact(const double* a, const double* b, const double* c, const double* d) {
  double h[96];
  const int n = orient3d_expansion(a, b, c, d, h);
  return sign(n, h);
}

// insphere = -det5 with det5 = sum_k (-1)^(k+1) |p_k|^2 orient3d(the other four in order)
// (the 5x5 [x y z w 1] determinant expanded along the lift column w).
int insphere_exact(const double* a, const double* b, const double* c, const double* d, const double* e) {
  const double* p[5] = {a, b, c, d, e};
  static thread_local double acc[2][5760];
  double o[96], w[6], prod[1152], work[2304];
  int acclen = 1, cur = 0;
  acc[0][0] = 0;
  for (int k = 0; k < 5; ++k) {
    const double* q[4];
    for (int i = 0, n = 0; i < 5; ++i)
      if (i != k) q[n++] = p[i];
    const int lo = orient3d_expansion(q[0], q[1], q[2], q[3], o);
    const int lw = lift_exact(p[k], w);
    const int lp = expansion_product(lo, o, lw, w, prod, work);
    // 0-based k: (-1)^(k+1) for 1-based k is + for k = 0, 2, 4; the result is -det5.
    if (k % 2 == 0) negate(lp, prod);
    acclen = expansion_sum(acclen, acc[cur], lp, prod, acc[1 - cur]);
    cur = 1 - cur;
  }
  return sign(acclen, acc[cur]);
}

namespace detail {

double orient3d_adapt(const double* a, const double* b, const double* c, const double* d) {
  double u[3], v[3], w[3];
  if (exact_difference(b, a, u) && exact_difference(c, a, v) && exact_difference(d, a, w)) {
    // Stage B: det [u; v; w] of exact doubles.
    const double all[9] = {u[0], u[1], u[2], v[0], v[1], v[2], w[0], w[1], w[2]};
    if (small_integers(all, 9)) {
      std::int64_t q[9];
      for (int i = 0; i < 9; ++i) q[i] = std::int64_t(all[i]);
      const std::int64_t det = q[2] * (q[3] * q[7] - q[4] * q[6]) - q[5] * (q[0] * q[7] - q[1] * q[6]) +
                               q[8] * (q[0] * q[4] - q[1] * q[3]);
      return double(det);
    }
    double h[24];
    const int n = det3_exact(u, v, w, h);
    return h[n - 1];
  }
  double h[96];  // stage C
  const int n = orient3d_expansion(a, b, c, d, h);
  return h[n - 1];
}

// Stage B in expansion arithmetic: D = (L_d M(a,b,c) - L_c M(a,b,d)) + (L_b M(a,c,d) -
// L_a M(b,c,d)) on the exact differences rows = (a-e, b-e, c-e, d-e); returns -D's sign-
// exact approximation (its largest component).
static double insphere_rows(const double* all) {
  const double* rows[4] = {all, all + 3, all + 6, all + 9};
  double m[24], l[6], t[4][288], work[576], s1[576], s2[576], h[1152];
  int len[4];
  for (int k = 0; k < 4; ++k) {
    const double* q[3];
    for (int i = 0, n = 0; i < 4; ++i)
      if (i != k) q[n++] = rows[i];
    const int lm = det3_exact(q[0], q[1], q[2], m);
    const int ll = lift_exact(rows[k], l);
    len[k] = expansion_product(lm, m, ll, l, t[k], work);
  }
  // D = -L_a M_a + L_b M_b - L_c M_c + L_d M_d, so -D = L_a M_a - L_b M_b + L_c M_c - L_d M_d.
  negate(len[1], t[1]);
  negate(len[3], t[3]);
  const int l1 = expansion_sum(len[0], t[0], len[1], t[1], s1);
  const int l2 = expansion_sum(len[2], t[2], len[3], t[3], s2);
  const int n = expansion_sum(l1, s1, l2, s2, h);
  return h[n - 1];
}

static bool exact_differences(const double* a, const double* b, const double* c, const double* d, const double* e,
                              double* all) {
  return exact_difference(a, e, all) && exact_difference(b, e, all + 3) && exact_difference(c, e, all + 6) &&
         exact_difference(d, e, all + 9);
}

double insphere_adapt(const double* a, const double* b, const double* c, const double* d, const double* e) {
  double all[12];
  if (!exact_differences(a, b, c, d, e, all)) return insphere_exact(a, b, c, d, e);  // stage C
  if (small_integers(all, 12)) return -double(LatticeInsphere(all).det);
  return insphere_rows(all);
}

int insphere_sos_adapt(const double* a, const double* b, const double* c, const double* d, const double* e,
                       const std::uint32_t* ids) {
  double all[12];
  double s;
  if (!exact_differences(a, b, c, d, e, all)) {
    s = insphere_exact(a, b, c, d, e);  // stage C
  } else if (small_integers(all, 12)) {
    const LatticeInsphere L(all);  // lattice input: one integer evaluation settles it
    if (L.det != 0) return L.det < 0 ? 1 : -1;
#ifdef VSEG_PREDICATE_COUNTERS
    g_insphere_zero.fetch_add(1, std::memory_order_relaxed);
#endif
    return L.sos(ids);
  } else {
    s = insphere_rows(all);
  }
  if (s != 0) return sign_of(s);
  return insphere_sos_zero(a, b, c, d, e, ids[0], ids[1], ids[2], ids[3], ids[4]);
}

}  // namespace detail

int insphere_sos_zero(const double* a, const double* b, const double* c, const double* d, const double* e,
                      std::uint32_t ia, std::uint32_t ib, std::uint32_t ic, std::uint32_t id, std::uint32_t ie) {
#ifdef VSEG_PREDICATE_COUNTERS
  g_insphere_zero.fetch_add(1, std::memory_order_relaxed);
#endif
  const double* p[5] = {a, b, c, d, e};
  const std::uint32_t ids[5] = {ia, ib, ic, id, ie};
  return sos_sign(ids, [&](int k) {
    const double* q[4];
    for (int i = 0, n = 0; i < 5; ++i)
      if (i != k) q[n++] = p[i];
    return sign_of(orient3d(q[0], q[1], q[2], q[3]));
  });
}

bool collinear_exact(const double* a, const double* b, const double* c) {
  static const int pairs[3][2] = {{0, 1}, {1, 2}, {2, 0}};
  for (const auto& pr : pairs) {
    // orient2d = m(a,b) - m(a,c) + m(b,c) over the projection (i, j).
    double mab[4], mac[4], mbc[4], s[8], h[12];
    const int l1 = minor2(a, b, pr[0], pr[1], mab);
    const int l2 = minor2(a, c, pr[0], pr[1], mac);
    const int l3 = minor2(b, c, pr[0], pr[1], mbc);
    negate(l2, mac);
    const int ls = expansion_sum(l1, mab, l2, mac, s);
    const int n = expansion_sum(ls, s, l3, mbc, h);
    if (sign(n, h) != 0) return false;
  }
  return true;
}

}  // namespace vseg
